"""``/v1/recordings``: a session's frames recorded as they are answered, over the WebSocket and HTTP; episodes;
a full disk or an unwritable directory answered clearly while the stream goes on; paths; auth."""

from __future__ import annotations

import hashlib
import os

import numpy as np
import pytest

from handretarget.record import RecordingStore, config_json
from handretarget.server.schemas import EXAMPLE_HAND

ID = "0" * 32


def start(client, **body) -> tuple[str, dict]:
    """A new session and a recording of it: (session id, the recording as POST answered it)."""
    session = client.post("/v1/sessions", json={}).json()["session"]
    r = client.post("/v1/recordings", json={"session": session, **body})
    assert r.status_code == 201, r.text
    return session, r.json()


def stored(client) -> RecordingStore:
    return client.app.state.recordings.store


def kp(hand, seq: int) -> dict:
    return {"type": "keypoints", "keypoints": (hand + seq * 1e-4).tolist(), "seq": seq, "t": seq / 30,
            "frame": "wrist"}  # fmt: skip


def test_a_session_streamed_over_the_websocket_is_recorded_as_answered(client, robots, hand, hand_jpeg, empty_jpeg):
    session, rec = start(client, task="pick up the cube", operator="ada")
    assert (rec["state"], rec["session"], rec["episode"], rec["frames"]) == ("recording", session, 0, 0)
    sent, answers = [], []
    with client.websocket_connect(f"/v1/stream?session={session}") as ws:
        for seq in (1, 2, 3):
            sent.append(kp(hand, seq))
            ws.send_json(sent[-1])
            answers.append(ws.receive_json())
        ws.send_json({"type": "frame", "seq": 10, "t": 4.5})
        ws.send_bytes(hand_jpeg)
        answers.append(ws.receive_json())
        ws.send_bytes(empty_jpeg)
        answers.append(ws.receive_json())
    assert [a["type"] for a in answers] == ["result"] * 5
    got = client.get(f"/v1/recordings/{rec['id']}").json()
    assert got["frames"] == 5 and got["episodes"][0]["frames"] == 5 and got["operator"] == "ada"
    mapper = robots.get("allegro_right")
    assert got["joint_names"] == mapper.joint_names
    assert got["config_hash"] == hashlib.sha256(config_json(mapper.config).encode()).hexdigest()
    with stored(client).reader(rec["id"]) as r:
        frames = list(r.frames(0))
    assert [f.client_seq for f in frames] == [1, 2, 3, 10, 11] and [f.seq for f in frames] == list(range(5))
    for f, m, a in zip(frames[:3], sent, answers, strict=False):
        assert f.human.kind == "keypoints" and f.human.frame == "wrist" and f.image is None
        assert f.human.values.tobytes() == np.array(m["keypoints"]).tobytes()  # as sent, bit for bit
        assert f.qpos.tobytes() == np.array(a["qpos"]).tobytes()  # as answered
        assert (f.t, f.solver.converged, f.solver.iterations) == (m["t"], a["converged"], a["iterations"])
        assert f.solver.ms > 0
    image, empty = frames[3], frames[4]
    assert image.image == hand_jpeg and image.image_size == (64, 48) and image.t == 4.5
    assert image.human.values.tobytes() == hand.tobytes() and image.human.frame == "world"
    assert image.qpos.tobytes() == np.array(answers[3]["qpos"]).tobytes()
    assert empty.image == empty_jpeg and empty.human is None and empty.qpos is None
    assert empty.reason == "no hand detected" and empty.solver is None


def test_http_routes_on_the_session_are_recorded_too(client, hand, hand_jpeg):
    session, rec = start(client, task="a")
    r = client.post("/v1/retarget", json={"session": session, "keypoints": [hand.tolist()] * 2, "seq": 5})
    assert r.status_code == 200
    r = client.post(f"/v1/frames?session={session}&seq=6&t=0.2", content=hand_jpeg,
                    headers={"content-type": "image/jpeg"})  # fmt: skip
    assert r.status_code == 200
    client.post("/v1/retarget", json={"keypoints": hand.tolist(), "seq": 99})  # no session: not recorded
    with stored(client).reader(rec["id"]) as r:
        frames = list(r.frames(0))
    assert [(f.client_seq, f.image is not None) for f in frames] == [(5, False), (5, False), (6, True)]
    assert frames[0].human.frame == "world" and frames[2].image == hand_jpeg and frames[2].t == 0.2


def test_episodes_open_close_and_only_open_ones_record(client, hand):
    session, rec = start(client)
    rid = rec["id"]
    assert rec["episode"] is None and rec["episodes"] == []
    url = f"/v1/recordings/{rid}"
    with client.websocket_connect(f"/v1/stream?session={session}") as ws:

        def send(*seqs):
            for seq in seqs:
                ws.send_json(kp(hand, seq))
                assert ws.receive_json()["type"] == "result"

        send(1, 2)  # before any episode: answered, not recorded
        first = client.post(f"{url}/episodes", json={"task": "a"})
        assert first.status_code == 201 and first.json()["index"] == 0
        send(3, 4)
        second = client.post(f"{url}/episodes", json={"task": "b"}).json()
        assert second["index"] == 1
        send(5)
        stop = client.post(f"{url}/episodes/1/stop")
        assert stop.status_code == 200 and stop.json()["closed_by"] == "stop" and stop.json()["frames"] == 1
        assert client.post(f"{url}/episodes/1/stop").json() == stop.json()  # again: unchanged
        send(6)  # between episodes: not recorded
        missing = client.post(f"{url}/episodes/5/stop")
        assert missing.status_code == 404 and missing.json()["error"]["code"] == "unknown_recording"
        got = client.post(f"{url}/stop").json()
        assert (got["state"], got["session"], got["stopped_by"], got["stopped_reason"]) == (
            "stopped", None, "stop", "stopped by request")  # fmt: skip
        late = client.post(f"{url}/episodes", json={"task": "c"})
        assert late.status_code == 409 and late.json()["error"]["code"] == "recording_conflict"
        send(7)  # the session streams on
    episodes = got["episodes"]
    assert [(e["index"], e["task"], e["closed_by"], e["frames"]) for e in episodes] == [
        (0, "a", "stop", 2), (1, "b", "stop", 1)]  # fmt: skip
    with stored(client).reader(rid) as r:
        assert [f.client_seq for f in r.frames(0)] == [3, 4] and [f.client_seq for f in r.frames(1)] == [5]
    assert [x["id"] for x in client.get("/v1/recordings").json()["recordings"]] == [rid]
    assert client.delete(url).json() == {"id": rid, "deleted": True}
    gone = client.get(url)
    assert gone.status_code == 404 and gone.json()["error"]["code"] == "unknown_recording"
    assert client.get("/v1/recordings").json() == {"recordings": []}


def test_a_second_recording_of_a_session_an_unknown_session_or_calibration_are_refused(client):
    session, rec = start(client, task="a")
    cases = [
        ({"session": session}, 409, "recording_conflict"),
        ({"session": "no-such-session"}, 404, "unknown_session"),
        ({"session": session, "calibration": "ada-0000"}, 404, "unknown_calibration"),
        ({"session": session, "task": ""}, 422, "validation_error"),
        ({"session": session, "robot": "allegro_left"}, 422, "validation_error"),
        ({"session": session, "operator": "../x"}, 422, "validation_error"),
    ]
    for body, status, code in cases:
        r = client.post("/v1/recordings", json=body)
        assert (r.status_code, r.json()["error"]["code"]) == (status, code), body
    client.post(f"/v1/recordings/{rec['id']}/stop")
    assert client.post("/v1/recordings", json={"session": session}).status_code == 201  # once stopped: a new one


def test_ending_the_session_stops_its_recording(client, hand):
    session, rec = start(client, task="a")
    client.post("/v1/retarget", json={"session": session, "keypoints": hand.tolist()})
    assert client.delete(f"/v1/sessions/{session}").status_code == 200
    got = client.get(f"/v1/recordings/{rec['id']}").json()
    assert (got["state"], got["stopped_reason"], got["frames"]) == ("stopped", "its session ended", 1)
    assert got["episodes"][0]["closed_by"] == "stop"


def test_a_server_shutting_down_closes_its_recordings_as_stopped(robots, factory, tmp_path, hand):
    from fastapi.testclient import TestClient

    from handretarget.server.app import create_app
    from handretarget.server.settings import Settings

    app = create_app(Settings(preload=(), data_dir=tmp_path / "data"), robots=robots, detector_factory=factory)
    with TestClient(app) as client:
        session, rec = start(client, task="a")
        client.post("/v1/retarget", json={"session": session, "keypoints": hand.tolist()})
    info = RecordingStore(tmp_path / "data" / "recordings").info(rec["id"])
    assert (info.stopped_by, info.episodes[0].closed_by, info.frames) == ("stop", "stop", 1)


@pytest.mark.parametrize("path", [
    "/v1/recordings/xyz", "/v1/recordings/" + "0" * 31, "/v1/recordings/" + "A" * 32, "/v1/recordings/%2e%2e",
    "/v1/recordings/..%2F..%2Fetc%2Fpasswd", "/v1/recordings/%2Fetc%2Fpasswd",
])  # fmt: skip
def test_ids_that_are_not_recording_ids_never_reach_the_disk(client, path):
    for method in ("get", "delete"):
        r = getattr(client, method)(path)
        assert r.status_code in (404, 422) and r.json()["error"]["code"] in ("validation_error", "not_found")


def test_a_symlinked_recording_is_refused_and_its_target_untouched(client, tmp_path):
    session, rec = start(client, task="a")
    client.post(f"/v1/recordings/{rec['id']}/stop")
    outside = tmp_path / "outside"
    stored(client).root.joinpath(rec["id"]).rename(outside)
    stored(client).root.joinpath(ID).symlink_to(outside)
    for method in ("get", "delete"):
        r = getattr(client, method)(f"/v1/recordings/{ID}")
        assert r.status_code == 422 and "symlink" in r.json()["error"]["message"]
    assert client.get("/v1/recordings").json() == {"recordings": []}
    assert (outside / "recording.sqlite").is_file()


def test_a_full_disk_stops_recording_with_an_error_for_that_frame_and_the_stream_goes_on(client, hand, full_disk):
    session, rec = start(client, task="a")
    answered = []
    with client.websocket_connect(f"/v1/stream?session={session}") as ws:
        for seq in (1, 2):
            ws.send_json(kp(hand, seq))
            answered.append(ws.receive_json())
        full_disk(client.app.state.recordings.recorder(rec["id"]).writer)
        seq = 2
        while answered[-1]["type"] == "result" and seq < 500:
            seq += 1
            ws.send_json(kp(hand, seq))
            answered.append(ws.receive_json())
        error = answered[-1]
        after = []
        for later in range(seq + 1, seq + 4):
            ws.send_json(kp(hand, later))
            after.append(ws.receive_json())
    assert error["type"] == "error" and error["seq"] == seq and error["error"]["code"] == "recording_stopped"
    message = error["error"]["message"]
    assert "database or disk is full" in message and "stopped" in message and "goes on" in message
    assert [a["type"] for a in after] == ["result"] * 3
    got = client.get(f"/v1/recordings/{rec['id']}").json()
    assert got["state"] == "stopped" and "database or disk is full" in got["stopped_reason"]
    assert got["episodes"][0]["closed_by"] == "recovered"  # left as a crash would leave it, then closed
    with stored(client).reader(rec["id"]) as r:
        recorded = [f.client_seq for f in r.frames(0)]
    assert recorded == [a["seq"] for a in answered if a["type"] == "result"]  # every answered frame, no more


def test_a_full_disk_on_an_http_frame_is_a_507_and_the_next_frame_is_answered(client, hand_jpeg, full_disk):
    session, rec = start(client, task="a")
    full_disk(client.app.state.recordings.recorder(rec["id"]).writer)
    url, headers = f"/v1/frames?session={session}", {"content-type": "image/jpeg"}
    big = hand_jpeg * 8  # a few pages each: the room left goes at once
    codes = [client.post(url, content=big, headers=headers).status_code for _ in range(4)]
    assert 507 in codes and codes[-1] == 200
    r = client.post(url, content=big, headers=headers)
    assert r.status_code == 200 and r.json()["hand"] is not None


@pytest.mark.parametrize("case", ["file", "read-only"])
def test_an_unwritable_data_directory_is_a_507_and_the_session_still_streams(make_client, tmp_path, hand, case):
    data = tmp_path / "data"
    if case == "file":
        data.write_text("a file where the data directory should be")
    else:
        data.mkdir()
        data.chmod(0o555)
        if os.access(data, os.W_OK):
            data.chmod(0o755)
            pytest.skip("this user writes into read-only directories (root); the 'file' case stands in")
    try:
        client = make_client(data_dir=data)
        session = client.post("/v1/sessions", json={}).json()["session"]
        r = client.post("/v1/recordings", json={"session": session, "task": "a"})
        assert r.status_code == 507 and r.json()["error"]["code"] == "storage_unavailable"
        assert "recordings" in r.json()["error"]["message"]
        with client.websocket_connect(f"/v1/stream?session={session}") as ws:
            ws.send_json(kp(hand, 1))
            assert ws.receive_json()["type"] == "result"
    finally:
        if case == "read-only":
            data.chmod(0o755)


def test_every_recordings_route_needs_the_token_off_loopback(make_client, token):
    client = make_client(host="0.0.0.0", token=token)
    paths = client.app.openapi()["paths"]  # every operation the app serves, however its routers nest
    routes = sorted((method.upper(), path) for path, ops in paths.items() if path.startswith("/v1/recordings")
                    for method in ops)  # fmt: skip
    assert len(routes) == 7, routes
    for method, path in routes:
        url = path.replace("{recording_id}", ID).replace("{index}", "0")
        body = {"json": {"session": "s", "task": "a"}} if method == "POST" else {}
        for auth in ({}, {"authorization": "Bearer wrong-token-0123456789"}):
            r = client.request(method, url, headers=auth, **body)
            assert r.status_code == 401 and r.json()["error"]["code"] == "unauthorized", (method, url)
        r = client.request(method, url, headers={"authorization": f"Bearer {token}"}, **body)
        assert r.status_code != 401, (method, url)


def test_exoskeleton_frames_on_a_recorded_session_are_recorded_with_their_poses(client):
    from handretarget.human.exoskeleton.calibration import TRACKED
    from handretarget.human.exoskeleton.simulated import SimulatedOperator

    operator = SimulatedOperator(3)
    arcs = {d: operator.sweep(d, 90.0, n=60).tolist() for d in TRACKED}
    calibration = client.post("/v1/calibrations", json={"operator": "ada", "arcs": arcs}).json()["id"]
    session, rec = start(client, task="grasp", operator="ada", calibration=calibration)
    assert rec["calibration"] == calibration
    frames = operator.frames(operator.motion(4))  # (4, 3, 4, 4) fingertip poses
    with client.websocket_connect(f"/v1/exoskeleton?calibration={calibration}&session={session}") as ws:
        replies = []
        for i, frame in enumerate(frames):
            ws.send_json({"type": "exo", "poses": frame.tolist(), "seq": i, "t": i / 100})
            replies.append(ws.receive_json())
    assert all(r["type"] == "human_joints" and r["robot"] == "allegro_right" for r in replies)
    with stored(client).reader(rec["id"]) as r:
        recorded = list(r.frames(0))
    assert [f.client_seq for f in recorded] == [0, 1, 2, 3]
    for f, frame, reply in zip(recorded, frames, replies, strict=True):
        assert f.human.kind == "exo_poses" and f.human.values.tobytes() == frame.tobytes()
        assert f.qpos.tobytes() == np.array(reply["qpos"]).tobytes()


def test_teleop_frames_on_a_recorded_session_keypoints_and_glove_are_recorded(client):
    from handretarget.human.glove import GloveCalibration

    session = client.post("/v1/sessions", json={"robot": "three_finger"}).json()["session"]
    rec = client.post("/v1/recordings", json={"session": session, "task": "teleop"}).json()
    glove = list(GloveCalibration.load("cyberglove_18").offset)
    hand = np.asarray(EXAMPLE_HAND)
    sent = [{"type": "teleop", "keypoints": (hand + k * 1e-3).tolist(), "frame": "wrist", "seq": k, "t": k / 30}
            for k in range(3)] + [{"type": "teleop", "glove": glove, "seq": 3, "t": 0.1}]  # fmt: skip
    with client.websocket_connect(f"/v1/teleop?session={session}&delay_s=0.05") as ws:
        replies = []
        for m in sent:
            ws.send_json(m)
            replies.append(ws.receive_json())
    assert [r["type"] for r in replies] == ["teleop_state"] * 4 and replies[0]["robot"] == "three_finger"
    with stored(client).reader(rec["id"]) as r:
        frames = list(r.frames(0))
    assert [f.client_seq for f in frames] == [0, 1, 2, 3]
    for f, m, reply in zip(frames[:3], sent, replies, strict=False):
        assert f.human.kind == "keypoints" and f.human.values.tobytes() == np.array(m["keypoints"]).tobytes()
        assert f.qpos.tobytes() == np.array(reply["qpos"]).tobytes() and f.solver.iterations >= 0
    glove_frame = frames[3]
    assert glove_frame.human.kind == "joint_angles" and glove_frame.human.values.shape == (20,)
    np.testing.assert_allclose(glove_frame.human.values, 0.0, atol=1e-9)  # the glove's flat open hand
    assert glove_frame.qpos.tobytes() == np.array(replies[3]["qpos"]).tobytes()


def test_teleop_on_a_session_of_another_robot_is_refused(client):
    from starlette.testclient import WebSocketDenialResponse

    session = client.post("/v1/sessions", json={}).json()["session"]  # allegro_right
    with pytest.raises(WebSocketDenialResponse) as err, client.websocket_connect(
        f"/v1/teleop?session={session}&robot=three_finger"
    ):
        pass
    assert err.value.status_code == 409 and "allegro_right" in err.value.json()["error"]["message"]


def test_streaming_on_a_session_keeps_it_and_its_recording_alive(make_client, hand):
    """Frames over the WebSocket use the session: past its idle time it still records; idle, it ends."""
    import time

    # 1.5 s idle: a loaded CI machine can stall for more than 0.6 s between creating the session and connecting
    client = make_client(session_idle_s=1.5)
    session, rec = start(client, task="long take")
    with client.websocket_connect(f"/v1/stream?session={session}") as ws:
        for seq in range(25):  # 2.5 s of streaming, well past the 1.5 s idle time
            ws.send_json(kp(hand, seq))
            assert ws.receive_json()["type"] == "result"
            time.sleep(0.1)
    got = client.get(f"/v1/recordings/{rec['id']}").json()
    assert got["state"] == "recording" and got["frames"] == 25
    time.sleep(3.0)  # now idle: the session expires and stops its recording
    assert client.get(f"/v1/recordings/{rec['id']}").json()["state"] == "stopped"
