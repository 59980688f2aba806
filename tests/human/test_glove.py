"""The glove input source: sensor mapping, calibration file, clipping, batching and the input boundary."""

from __future__ import annotations

import os

import numpy as np
import pytest

from handretarget.config import available_configs
from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.glove import GLOVES_DIR, N_SENSORS, SENSORS, UNUSED_SENSORS, Glove, GloveCalibration
from handretarget.human.hand_model import JOINT_NAMES, TIP_KEYPOINTS, HandShape, HumanHandModel

DEG = np.pi / 180.0
J = {name: i for i, name in enumerate(JOINT_NAMES)}
S = {name: i for i, name in enumerate(SENSORS)}
ABD = [J[f"{f}_abd"] for f in ("index", "middle", "ring", "little")]
# Each sensor that drives one joint alone (the others held at their offsets), and the sign of that drive.
SINGLE = {
    "thumb_rotation": ("thumb_cmc_abd", 1),
    "thumb_index_abd": ("thumb_cmc_flex", 1),
    "thumb_mcp": ("thumb_mcp", 1),
    "thumb_ip": ("thumb_ip", 1),
    **{f"{f}_{j}": (f"{f}_{j}", 1) for f in ("index", "middle", "ring", "little") for j in ("mcp", "pip")},
    "middle_index_abd": ("index_abd", 1),
    "ring_middle_abd": ("ring_abd", -1),
    "little_ring_abd": ("little_abd", -1),
}


@pytest.fixture(scope="module")
def calibration() -> GloveCalibration:
    return GloveCalibration.load("cyberglove_18")


@pytest.fixture(scope="module")
def glove(calibration) -> Glove:
    return Glove(calibration)


def glove_pose(model: HumanHandModel, n: int, seed: int = 0) -> np.ndarray:
    """(n, 20) random in-range poses the glove can express: middle_abd = 0 (its reference), DIPs coupled."""
    u = np.random.default_rng(seed).uniform(size=(n, model.n_joints))
    q = model.lower + u * (model.upper - model.lower)
    q[:, J["middle_abd"]] = 0.0
    # little_abd is chained from ring_abd through one ±20° sensor: keep their gap inside the sensor's span
    q[:, J["little_abd"]] = np.clip(
        q[:, J["little_abd"]], q[:, J["ring_abd"]] - 20 * DEG, q[:, J["ring_abd"]] + 20 * DEG
    )
    return model.couple(q)


def test_round_trip_reproduces_the_measured_joints(glove):
    q = glove_pose(glove.model, 200)
    raw = glove.raw_from_angles(q)
    assert raw.shape == (200, N_SENSORS) and raw.min() >= 0.0 and raw.max() <= 255.0
    q_back, clipped = glove.joint_angles(raw)
    assert np.abs(q_back - q).max() < 1e-12
    assert not clipped.any()
    assert np.array_equal(q_back, glove.model.couple(q_back))  # DIPs are couple(PIP) exactly


def test_abduction_is_relative_to_the_middle_finger(glove):
    q = glove_pose(glove.model, 20, seed=1)
    shifted = q.copy()
    shifted[:, ABD] += 5.0 * DEG  # the whole fan turns: no between-finger angle changes
    assert np.abs(glove.raw_from_angles(shifted) - glove.raw_from_angles(q)).max() < 1e-9
    q_back, _ = glove.joint_angles(glove.raw_from_angles(shifted))
    assert np.abs(q_back[:, ABD] - q[:, ABD]).max() < 1e-12  # read back with middle_abd = 0


@pytest.mark.parametrize("sensor", list(SINGLE))
def test_default_calibration_spans_each_joint_range(glove, calibration, sensor):
    joint, sign = SINGLE[sensor]
    raw = np.tile(np.array(calibration.offset), (256, 1))
    raw[:, S[sensor]] = np.arange(256.0)
    q, clipped = glove.joint_angles(raw)
    lo, hi = glove.model.lower[J[joint]], glove.model.upper[J[joint]]
    ends = (lo, hi) if sign * calibration.gain[S[sensor]] > 0 else (hi, lo)
    assert abs(q[0, J[joint]] - ends[0]) < 1e-9 and abs(q[-1, J[joint]] - ends[1]) < 1e-9
    assert not clipped.any()
    moved = {J[joint], J[joint] + 1} if joint.endswith("pip") else {J[joint]}  # a PIP drags its DIP along
    if sensor == "ring_middle_abd":  # the little finger is chained from the ring finger
        moved.add(J["little_abd"])
        assert np.array_equal(q[:, J["little_abd"]], q[:, J["ring_abd"]])
    assert np.abs(np.delete(q, sorted(moved), axis=1)).max() == 0.0


def test_unused_sensors_change_no_joint_but_stay_readable(glove, calibration):
    raw = np.array(calibration.offset)
    moved = raw.copy()
    for name in UNUSED_SENSORS:
        moved[S[name]] = 255.0
    assert np.array_equal(glove.joint_angles(moved)[0], glove.joint_angles(raw)[0])
    assert glove.sensor_angles(moved)[S["wrist_flexion"]] == pytest.approx(80.0 * DEG, abs=1e-9)
    assert glove.sensor_angles(moved)[S["palm_arch"]] == pytest.approx(40.0 * DEG, abs=1e-9)


def test_open_hand_is_the_straight_model_hand(glove, calibration):
    p_wrist_tips = glove.fingertips(calibration.offset)  # raw at every offset: all angles zero
    assert np.abs(p_wrist_tips - glove.model.keypoints(np.zeros(20))[list(TIP_KEYPOINTS)]).max() < 1e-12
    assert np.abs(p_wrist_tips[2] - [0.0, 0.0, glove.model.shape.hand_length]).max() < 1e-12  # middle tip on +z


def test_rest_pose_from_raw_gives_the_model_rest_keypoints(glove):
    q_rest = glove.model.rest_pose()
    p_wrist_kp = glove.keypoints(glove.raw_from_angles(q_rest))
    assert np.abs(p_wrist_kp - glove.model.keypoints(q_rest)).max() < 1e-9


def test_left_hand_model_mirrors_the_keypoints(calibration):
    raw = Glove(calibration).raw_from_angles(HumanHandModel().rest_pose())
    right = Glove(calibration).keypoints(raw)
    left = Glove(calibration, HumanHandModel(HandShape(side="left"))).keypoints(raw)
    assert np.abs(left - right * [1.0, -1.0, 1.0]).max() < 1e-15


def test_batch_and_single_agree(glove):
    raw = np.random.default_rng(2).uniform(-20.0, 275.0, size=(7, N_SENSORS))  # some out of range: clipped
    q, clipped = glove.joint_angles(raw)
    assert clipped.any()
    for t in range(7):
        q_t, clipped_t = glove.joint_angles(raw[t])
        assert np.array_equal(q_t, q[t]) and np.array_equal(clipped_t, clipped[t])
        assert np.array_equal(glove.keypoints(raw[t]), glove.keypoints(raw)[t])
        assert np.array_equal(glove.fingertips(raw[t]), glove.fingertips(raw)[t])
    assert glove.keypoints(raw).shape == (7, 21, 3) and glove.fingertips(raw).shape == (7, 5, 3)


def test_clipping_is_reported_per_joint(glove, calibration):
    raw = np.array(calibration.offset)
    raw[S["index_pip"]] = 300.0  # beyond 255: more than 110 deg
    raw[S["ring_middle_abd"]] = 0.0  # ring 20 deg away from the middle ...
    raw[S["little_ring_abd"]] = 0.0  # ... and the little another 20 deg: 40 deg, past its 20
    q, clipped = glove.joint_angles(raw)
    assert clipped.sum() == 2 and clipped[J["index_pip"]] and clipped[J["little_abd"]]
    assert q[J["index_pip"]] == glove.model.upper[J["index_pip"]]
    assert q[J["index_dip"]] == pytest.approx(2.0 / 3.0 * 110.0 * DEG, abs=1e-12)  # from the clipped PIP
    assert q[J["little_abd"]] == pytest.approx(20.0 * DEG, abs=1e-12)
    assert q[J["ring_abd"]] == pytest.approx(20.0 * DEG, abs=1e-9)


def test_a_large_coupling_clips_the_dip(calibration):
    glove = Glove(calibration, HumanHandModel(HandShape(dip_coupling=1.0)))
    raw = np.array(calibration.offset)
    raw[S["middle_pip"]] = 255.0  # PIP 110 deg → DIP 110, past 80
    q, clipped = glove.joint_angles(raw)
    assert q[J["middle_dip"]] == pytest.approx(80.0 * DEG, abs=1e-12)
    assert np.flatnonzero(clipped).tolist() == [J["middle_dip"]]


@pytest.mark.parametrize(
    "raw, words",
    [
        (np.zeros(17), ["raw", "(18,)", "(17,)"]),
        (np.zeros((2, 3, 18)), ["raw", "(T, 18)"]),
        (np.float64(1.0), ["raw", "(18,)"]),
        (np.r_[np.nan, np.zeros(17)], ["raw", "1 non-finite"]),
        (np.full((3, 18), np.inf), ["raw", "54 non-finite"]),
        (["a"] * 18, ["raw", "numeric", "(18,)"]),
        (None, ["raw", "numeric"]),
        ([[1.0] * 18, [1.0] * 17], ["raw", "(18,)"]),
    ],
)
def test_bad_raw_raises_invalid_input(glove, raw, words):
    with pytest.raises(InvalidInput) as exc:
        glove.keypoints(raw)
    assert all(w in str(exc.value) for w in words), str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_bad_angles_and_arguments_raise_invalid_input(glove, calibration):
    with pytest.raises(InvalidInput, match=r"q: expected shape \(20,\) or \(T, 20\)"):
        glove.raw_from_angles(np.zeros(16))
    with pytest.raises(InvalidInput, match="calibration: expected a GloveCalibration"):
        Glove("cyberglove_18")
    with pytest.raises(InvalidInput, match="model: expected a HumanHandModel"):
        Glove(calibration, model=HandShape())


def write_calibration(tmp_path, text: str):
    path = tmp_path / "glove.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, words",
    [
        ("gain: [1.0]\noffset: [0.0]\n", ["gain", "expected 18 values", "got 1"]),
        (f"gain: {[1.0] * 18}\noffset: {[0.0] * 18}\nscale: 2\n", ["scale", "Extra inputs"]),
        (f"gain: {[0.0] + [1.0] * 17}\noffset: {[0.0] * 18}\n", ["gain", "zero gain", "thumb_rotation"]),
        (f"gain: {[1.0] * 18}\noffset: [{', '.join(['0.0'] * 17)}, .nan]\n", ["offset", "wrist_abduction"]),
        (f"gain: {[1.0] * 18}\n", ["offset", "Field required"]),
        ("- 1\n- 2\n", ["expected a mapping"]),
        ("gain: [1.0\n", ["not valid YAML"]),
    ],
)
def test_bad_calibration_file_raises_config_error(tmp_path, text, words):
    path = write_calibration(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        GloveCalibration.load(path)
    assert str(path) in str(exc.value)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_unknown_calibration_name_lists_the_known_ones():
    with pytest.raises(ConfigError, match="cyberglove_18"):
        GloveCalibration.load("cyberglove_22")


def test_calibration_is_frozen_and_kept_out_of_the_robot_configs(calibration):
    with pytest.raises(ValueError):
        calibration.gain = (1.0,) * 18
    assert (GLOVES_DIR / "cyberglove_18.yaml").is_file() and "cyberglove_18" not in available_configs()


def test_a_calibration_file_edited_on_disk_is_read_again(tmp_path):
    path = write_calibration(tmp_path, f"gain: {[1.0] * 18}\noffset: {[0.0] * 18}\n")
    assert GloveCalibration.load(path).gain == (1.0,) * 18
    assert GloveCalibration.load(path) is GloveCalibration.load(path)  # parsed once while unchanged
    path.write_text(f"gain: {[2.0] * 18}\noffset: {[0.0] * 18}\n")  # same size: the mtime tells
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 10**9))
    assert GloveCalibration.load(path).gain == (2.0,) * 18
    path.write_text("gain: [1.0\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        GloveCalibration.load(path)
