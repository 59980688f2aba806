"""Each route's answer on good input: health, robots, retarget, frames, sessions."""

from __future__ import annotations

import time

import numpy as np
import pytest

from handretarget.retarget.mappers import load_mapper
from handretarget.server.schemas import EXAMPLE_HAND
from tests.conftest import BROUGHT_CONFIGS

HAND = np.asarray(EXAMPLE_HAND)


def test_health_and_openapi_docs(client):
    r = client.get("/health")
    assert r.status_code == 200 and r.json()["status"] == "ok"
    schema = client.get("/openapi.json").json()
    assert set(schema["paths"]) == {
        "/health", "/v1/robots", "/v1/retarget", "/v1/frames", "/v1/sessions", "/v1/sessions/{session_id}",
        "/v1/check", "/v1/calibrations", "/v1/calibrations/{calibration_id}", "/v1/exoskeleton",
        "/v1/recordings", "/v1/recordings/{recording_id}", "/v1/recordings/{recording_id}/stop",
        "/v1/recordings/{recording_id}/episodes", "/v1/recordings/{recording_id}/episodes/{index}/stop",
        "/v1/devices", "/v1/hand",
    }
    request = schema["components"]["schemas"]["RetargetRequest"]
    assert request["examples"][0]["robot"] == "allegro_right" and len(request["examples"][0]["keypoints"]) == 21
    for path in schema["paths"].values():
        for op in path.values():
            assert "200" in op["responses"] or "201" in op["responses"]
    assert client.get("/docs").status_code == 200


def test_robots_lists_configs_with_limits(client, robots, monkeypatch):
    monkeypatch.delenv("HANDRETARGET_URDF_DIR", raising=False)
    body = client.get("/v1/robots").json()
    assert body["default"] == "allegro_right"
    assert [r["name"] for r in body["robots"]] == [
        "allegro_left", "allegro_left_cartesian", "allegro_left_hybrid", "allegro_left_joint", "allegro_left_pinch",
        "allegro_right", "allegro_right_cartesian", "allegro_right_coupled", "allegro_right_hybrid",
        "allegro_right_joint", "allegro_right_pinch", "leap_left", "leap_right", "three_finger",
    ]
    # the hands whose URDF the user brings (HANDRETARGET_URDF_DIR unset here), each with the file it wants
    assert sorted(body["unavailable"]) == sorted(BROUGHT_CONFIGS)
    assert "'inspire_hand/inspire_hand_right.urdf'" in body["unavailable"]["inspire_right"]
    right = next(r for r in body["robots"] if r["name"] == "allegro_right")
    r = robots.get("allegro_right")
    assert right["hand"] == "right" and right["joint_names"] == r.joint_names
    assert [j["lower"] for j in right["joints"]] == pytest.approx(r.lower.tolist())
    assert [j["upper"] for j in right["joints"]] == pytest.approx(r.upper.tolist())


def test_a_hand_whose_urdf_the_server_lacks_is_unavailable_and_says_why(client, hand, monkeypatch):
    monkeypatch.delenv("HANDRETARGET_URDF_DIR", raising=False)
    reply = client.post("/v1/retarget", json={"keypoints": hand.tolist(), "frame": "wrist", "robot": "shadow_right"})
    error = reply.json()["error"]
    assert reply.status_code == 503 and error["code"] == "robot_unavailable"
    assert "'shadow_hand/shadow_hand_right.urdf' from the URDF folder, which is not set" in error["message"]


def test_retarget_one_hand_matches_the_library(client, robots, hand):
    r = robots.get("allegro_right")
    body = client.post("/v1/retarget", json={"keypoints": hand.tolist(), "frame": "wrist", "seq": 7}).json()
    expected = r.retarget_batch(hand[None], frame="wrist")
    assert body["robot"] == "allegro_right" and body["joint_names"] == r.joint_names and body["seq"] == 7
    assert np.allclose(body["qpos"], expected.qpos[0], atol=1e-9)
    assert body["converged"] is True and body["cost"] == pytest.approx(float(expected.cost[0]))
    assert np.all(np.asarray(body["qpos"]) >= r.lower - 1e-12) and np.all(np.asarray(body["qpos"]) <= r.upper + 1e-12)


def test_retarget_batch_and_world_frame(client, synthetic_sequences, robots):
    kp = synthetic_sequences["pinch"][::20]  # (6, 21, 3), wrist frame
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    moved = kp @ rot.T + [0.3, -0.1, 0.5]  # the same hands turned and moved
    a = client.post("/v1/retarget", json={"keypoints": kp.tolist()}).json()  # frame "world": estimated
    b = client.post("/v1/retarget", json={"keypoints": moved.tolist()}).json()
    assert np.asarray(a["qpos"]).shape == (6, 16) and len(a["cost"]) == 6 and len(a["converged"]) == 6
    assert np.allclose(a["qpos"], b["qpos"], atol=1e-6)


def test_retarget_left_robot_and_image_landmarks(client, hand):
    left = hand * [1.0, -1.0, 1.0]  # a mirror image is a left hand
    body = client.post("/v1/retarget", json={"keypoints": left.tolist(), "robot": "allegro_left", "frame": "wrist"})
    assert body.status_code == 200 and body.json()["robot"] == "allegro_left"
    img = np.c_[0.5 + 2 * hand[:, 1:], hand[:, :1]].tolist()  # the palm facing the camera, normalised
    r = client.post("/v1/retarget", json={"keypoints": img, "landmarks": "image", "image_size": [640, 480]})
    assert r.status_code == 200 and len(r.json()["qpos"]) == 16


def test_session_warm_start_and_filter(client, synthetic_sequences):
    kp = synthetic_sequences["open_close"][:30:3]
    sid = client.post("/v1/sessions", json={"filter": {"kind": "lowpass", "alpha": 0.2}}).json()["session"]
    outs = [client.post("/v1/retarget", json={"keypoints": k.tolist(), "frame": "wrist", "session": sid}).json()
            for k in kp]
    assert all(o["session"] == sid for o in outs)
    q = np.array([o["qpos"] for o in outs])
    cold = np.asarray(client.post("/v1/retarget", json={"keypoints": kp.tolist(), "frame": "wrist"}).json()["qpos"])
    # lowpass α = 0.2: the first answer is the solve itself, later ones lag behind the unfiltered solves
    assert np.allclose(q[0], cold[0], atol=1e-3)
    assert np.abs(q[-1] - cold[-1]).max() > 1e-3
    batch = client.post("/v1/retarget", json={"keypoints": kp.tolist(), "frame": "wrist", "session": sid}).json()
    assert np.asarray(batch["qpos"]).shape == (10, 16)


def test_session_create_options_and_delete(client, robots):
    r = client.post("/v1/sessions", json={"robot": "allegro_left", "warm_start": False, "mirrored": True})
    assert r.status_code == 201
    body = r.json()
    assert body["robot"] == "allegro_left" and body["warm_start"] is False and body["mirrored"] is True
    assert body["filter"] == robots.get("allegro_left").config.filter.model_dump()  # the config's filter
    assert body["filter"]["kind"] == "one_euro" and body["idle_timeout_s"] == 300.0
    d = client.delete(f"/v1/sessions/{body['session']}")
    assert d.status_code == 200 and d.json() == {"session": body["session"], "deleted": True}
    again = client.delete(f"/v1/sessions/{body['session']}")
    assert again.status_code == 404 and again.json()["error"]["code"] == "unknown_session"


def test_frames_raw_jpeg_png_and_multipart(client, factory, hand_jpeg, hand, encode_image):
    png = encode_image(np.full((40, 30, 3), 220, np.uint8), ".png")
    for kwargs in (
        {"content": hand_jpeg, "headers": {"content-type": "image/jpeg"}},
        {"content": png, "headers": {"content-type": "image/png"}},
        {"files": {"file": ("hand.jpg", hand_jpeg, "image/jpeg")}},
    ):
        r = client.post("/v1/frames?seq=3", **kwargs)
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["seq"] == 3 and body["reason"] is None and body["hand"]["handedness"] == "right"
        assert np.allclose(body["hand"]["keypoints"], hand) and len(body["qpos"]) == 16
    assert body["hand"]["image_size"] == [64, 48]
    assert all(d.static_image_mode for d in factory.made) and len(factory.made) <= 2  # the stateless pool


def test_frames_without_a_hand_answer_200_with_a_reason(client, empty_jpeg):
    r = client.post("/v1/frames", content=empty_jpeg, headers={"content-type": "image/jpeg"})
    assert r.status_code == 200
    body = r.json()
    assert body["hand"] is None and body["reason"] == "no hand detected" and body["qpos"] is None


def test_frames_with_the_other_sides_hand_are_not_retargeted(client, hand_jpeg):
    r = client.post("/v1/frames?robot=allegro_left", content=hand_jpeg, headers={"content-type": "image/jpeg"})
    body = r.json()
    assert r.status_code == 200 and body["hand"]["handedness"] == "right" and body["qpos"] is None
    assert body["reason"] == "a right hand; allegro_left follows a left hand"


def test_frames_on_a_session_use_its_tracking_detector(client, factory, hand_jpeg, empty_jpeg):
    sid = client.post("/v1/sessions", json={"mirrored": True}).json()["session"]
    for data in (hand_jpeg, empty_jpeg, hand_jpeg):
        r = client.post(f"/v1/frames?session={sid}", content=data, headers={"content-type": "image/jpeg"})
        assert r.status_code == 200 and r.json()["session"] == sid
    tracking = [d for d in factory.made if not d.static_image_mode]
    assert len(tracking) == 1 and tracking[0].mirrored and tracking[0].calls == 3
    client.delete(f"/v1/sessions/{sid}")
    assert tracking[0].closed


def test_sessions_are_bounded_and_expire(make_client, hand):
    client = make_client(max_sessions=2, session_idle_s=1.0)  # not less: a loaded machine may stall that long
    ids = [client.post("/v1/sessions", json={}).json()["session"] for _ in range(2)]
    full = client.post("/v1/sessions", json={})
    assert full.status_code == 429 and full.json()["error"]["code"] == "too_many_sessions"
    client.delete(f"/v1/sessions/{ids[0]}")
    assert client.post("/v1/sessions", json={}).status_code == 201
    store = client.app.state.sessions
    assert len(store) == 2
    time.sleep(1.5)  # idle 1 s; the lifespan's sweeper runs every idle / 4 = 0.25 s here
    assert len(store) == 0
    r = client.post("/v1/retarget", json={"keypoints": hand.tolist(), "session": ids[1]})
    assert r.status_code == 404 and r.json()["error"]["code"] == "unknown_session"


def test_session_robot_conflict_is_409(client, hand):
    sid = client.post("/v1/sessions", json={"robot": "allegro_left"}).json()["session"]
    r = client.post("/v1/retarget", json={"keypoints": hand.tolist(), "session": sid, "robot": "allegro_right"})
    assert r.status_code == 409 and r.json()["error"]["code"] == "session_conflict"


def test_the_service_serves_the_three_finger_hand(client) -> None:
    """``mapper: five_to_three`` configs go through the same routes (the mapper's own tests: tests/retarget)."""
    body = client.post("/v1/retarget", json={"keypoints": HAND.tolist(), "robot": "three_finger", "frame": "wrist"})
    assert body.status_code == 200, body.text
    out = body.json()
    assert out["joint_names"] == [f"finger{k}_joint{j}" for k in (1, 2, 3) for j in (1, 2, 3)]
    np.testing.assert_allclose(out["qpos"], load_mapper("three_finger").retarget(HAND, frame="wrist").qpos)
