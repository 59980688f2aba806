"""The inputs docs/service.md's requests send (fixtures/service/): what their generator writes, and answered by
a real app as the docs show — the request body validates and retargets, MediaPipe finds a right hand in
``hand.jpg`` and none in ``empty.jpg``."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from handretarget.server.app import DEFAULT
from handretarget.server.registry import RobotRegistry
from handretarget.server.schemas import EXAMPLE_HAND, RetargetRequest

INPUTS = Path(__file__).resolve().parents[2] / "fixtures" / "service"
JPEG_LEVELS = 2  # another libjpeg may round a few pixel values differently; a changed drawing moves hundreds


def _generator():
    spec = importlib.util.spec_from_file_location("make_service_inputs", INPUTS / "make_service_inputs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _decoded(data: bytes) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR).astype(np.int16)


@pytest.fixture(scope="module")
def inputs() -> dict[str, bytes]:
    return {name: (INPUTS / name).read_bytes() for name in ("retarget_request.json", "hand.jpg", "empty.jpg")}


@pytest.fixture
def client(make_client):
    """A real app: the shipped configs, loaded on demand, and the default (MediaPipe) detector."""
    return make_client(robots=RobotRegistry(), detector_factory=DEFAULT)


def test_the_committed_inputs_are_a_fresh_build(inputs) -> None:
    fresh = _generator().build()
    assert sorted(fresh) == sorted(inputs)
    assert inputs["retarget_request.json"] == fresh["retarget_request.json"]
    for name in ("hand.jpg", "empty.jpg"):
        committed, rebuilt = _decoded(inputs[name]), _decoded(fresh[name])
        assert committed.shape == rebuilt.shape == (480, 400, 3), name
        assert np.abs(committed - rebuilt).max() <= JPEG_LEVELS, name
        assert len(inputs[name]) < 20_000, name  # small enough to ship and to post


def test_the_request_body_is_the_schema_example_and_retargets(client, inputs) -> None:
    text = inputs["retarget_request.json"]
    body = RetargetRequest.model_validate_json(text)
    assert (body.robot, body.frame, body.seq) == ("allegro_right", "wrist", 1)
    assert json.loads(text)["keypoints"] == EXAMPLE_HAND
    r = client.post("/v1/retarget", content=text, headers={"content-type": "application/json"})
    assert r.status_code == 200, r.text
    answer = r.json()
    assert answer["robot"] == "allegro_right" and answer["seq"] == 1 and answer["converged"] is True
    assert len(answer["qpos"]) == 16 and np.isfinite(answer["qpos"]).all()


def test_mediapipe_sees_a_right_hand_in_hand_jpg_statelessly_and_in_a_session(client, inputs) -> None:
    r = client.post("/v1/frames", content=inputs["hand.jpg"], headers={"content-type": "image/jpeg"})
    assert r.status_code == 200, r.text
    answer = r.json()
    assert answer["hand"]["handedness"] == "right" and answer["hand"]["score"] > 0.7
    assert answer["hand"]["image_size"] == [400, 480] and answer["reason"] is None
    assert len(answer["qpos"]) == 16 and answer["converged"] is True
    session = client.post("/v1/sessions", json={"robot": "allegro_right"}).json()["session"]
    tracked = client.post(f"/v1/frames?session={session}&seq=1", content=inputs["hand.jpg"],
                          headers={"content-type": "image/jpeg"}).json()  # fmt: skip
    assert tracked["hand"]["handedness"] == "right" and tracked["seq"] == 1 and tracked["qpos"] is not None


def test_mediapipe_sees_no_hand_in_empty_jpg(client, inputs) -> None:
    r = client.post("/v1/frames", files={"file": ("empty.jpg", inputs["empty.jpg"], "image/jpeg")})
    assert r.status_code == 200, r.text
    answer = r.json()
    assert answer["hand"] is None and answer["reason"] == "no hand detected" and answer["qpos"] is None
