"""Input devices: every file in handretarget/human/devices is found and registered by its kind; a reading
becomes the hand a mapper reads and what a recording keeps; a bad reading is refused naming the field; a new
device is one subclass, taken by the stream and the command line without a change to either."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from pydantic import BaseModel

from handretarget.errors import InvalidInput
from handretarget.human import devices
from handretarget.human.devices import DEVICES, Device, Reading, open_device
from handretarget.human.glove import Glove, GloveCalibration
from handretarget.human.hand_model import HandShape, HumanHandModel
from handretarget.retarget.mappers import load_mapper
from handretarget.stream import Stream
from tests.export.recording import run_cli


def _raw(angles: np.ndarray) -> np.ndarray:
    glove = Glove(GloveCalibration.load("cyberglove_18"), HumanHandModel(HandShape(side="right")))
    return glove.raw_from_angles(angles)


def test_every_device_file_is_registered_by_its_kind():
    files = sorted(p.stem for p in Path(devices.__file__).parent.glob("*.py") if p.stem not in ("__init__", "base"))
    assert list(DEVICES) == sorted(DEVICES) and sorted(DEVICES) == files  # one file a device, named as its kind


def test_a_glove_reading_gives_its_joint_angles_and_the_keypoints_they_make():
    q = np.zeros(20)
    q[5:8] = [0.4, 0.8, 0.5]  # index MCP, PIP and DIP in JOINT_NAMES order are fitted from the raw counts
    reading = open_device("glove", "right").read({"values": _raw(q).tolist()})
    assert reading.given == "joint_angles" and reading.frame == "wrist" and reading.given_frame is None
    assert reading.hand.single and reading.hand.p_wrist_keypoints.shape == (1, 21, 3)
    np.testing.assert_array_equal(reading.values, reading.hand.joint_angles[0])


def test_a_keypoints_reading_is_kept_as_given(synthetic_sequences):
    p = synthetic_sequences["pinch"][0]
    reading = open_device("keypoints", "right").read({"keypoints": p.tolist(), "frame": "wrist"})
    assert (reading.given, reading.frame, reading.given_frame) == ("keypoints", "wrist", "wrist")
    np.testing.assert_array_equal(reading.values, p)


@pytest.mark.parametrize("kind, data, field", [
    ("glove", {"values": "many"}, "values"),
    ("glove", {"values": [1.0] * 18, "extra": 2}, "extra"),
    ("glove", {"values": [1.0] * 17}, "values: List should have at least 18 items"),
    ("keypoints", {"keypoints": [[0.0, 0.0, 0.0]] * 21, "frame": "camera"}, "frame"),
])  # fmt: skip
def test_a_bad_reading_is_refused_naming_the_field(kind, data, field):
    with pytest.raises(InvalidInput, match=rf"{kind} reading: {field}"):
        open_device(kind, "right").read(data)


def test_an_unknown_device_lists_the_known_ones():
    with pytest.raises(InvalidInput, match=r"'sonar' is not one of \['glove', 'keypoints'\]"):
        open_device("sonar", "right")


class _Sliders(BaseModel):
    flex: float


class Sliders(Device):
    """A device the package does not have: one slider closing every finger joint together."""

    kind = "sliders"
    Fields = _Sliders

    def reading(self, fields: _Sliders) -> Reading:
        from handretarget.human.hand_model import HumanHandModel
        from handretarget.human.state import HandState

        q = np.full((1, 20), fields.flex)
        state = HandState(self.side, HumanHandModel().keypoints(q), joint_angles=q, single=True)
        return Reading(state, "wrist", "joint_angles", q[0])


@pytest.fixture(scope="module")
def joint_mapper():
    return load_mapper("allegro_right_joint")


def test_a_new_device_reaches_the_stream_and_its_recording(joint_mapper):
    mapper = joint_mapper
    written = []

    class Recording:
        def publish(self, robot, records):
            written.extend(records)

    stream = Stream.of(mapper, outputs=[Recording()])
    res = stream.solve_reading(mapper.config.name, Sliders("right").read({"flex": 0.3}), t=0.5, seq=4)
    assert np.isfinite(res.qpos).all() and len(written) == 1
    assert written[0].human.kind == "joint_angles" and written[0].t == 0.5 and written[0].client_seq == 4
    np.testing.assert_array_equal(written[0].human.values, np.full(20, 0.3))


def test_the_command_line_streams_a_file_of_readings(tmp_path, joint_mapper):
    q = np.zeros((12, 20))
    q[:, 5:8] = np.linspace(0.0, 1.0, 12)[:, None] * [0.8, 1.2, 0.6]
    lines = [json.dumps({"device": "glove", "reading": {"values": r.tolist()}, "t": k / 30})
             for k, r in enumerate(_raw(q))]  # fmt: skip
    (tmp_path / "glove.jsonl").write_text("\n".join(lines) + "\n")
    code, _, err = run_cli("retarget", tmp_path / "glove.jsonl", "-o", tmp_path / "out.npz",
                           "--config", "allegro_right_joint")  # fmt: skip
    assert code == 0, err
    with np.load(tmp_path / "out.npz") as out:
        qpos = out["qpos"]
    mapper = joint_mapper
    stream, device = Stream.of(mapper), open_device("glove", "right")
    alone = [stream.solve_reading(mapper.config.name, device.read({"values": r.tolist()}), t=k / 30).qpos
             for k, r in enumerate(_raw(q))]  # fmt: skip
    np.testing.assert_array_equal(qpos, np.stack(alone))
    assert np.ptp(qpos, axis=0).max() > 0.1  # the hand closed, and so did the robot


@pytest.mark.parametrize("text, why", [
    ('{"device": "glove"}\n', "expected"),
    ('{"device": "glove", "reading": {}}\n{"device": "keypoints", "reading": {}}\n', "one device"),
    ('{"device": "glove", "reading": {}, "t": "soon"}\n', "t: expected a finite number"),
    ("not json\n", "not valid JSON"),
])  # fmt: skip
def test_a_bad_readings_file_exits_2_naming_the_line(tmp_path, text, why):
    (tmp_path / "in.jsonl").write_text(text)
    code, _, err = run_cli("retarget", tmp_path / "in.jsonl", "-o", tmp_path / "out.npz")
    assert code == 2 and why in err and not (tmp_path / "out.npz").exists()
