"""``handretarget record VIDEO -o DIR`` and ``handretarget recordings DIR``: a video as one recorded episode."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from fastapi.testclient import TestClient

from handretarget.record import RecordingMeta, RecordingStore, config_json
from handretarget.server.app import create_app
from handretarget.server.record_schemas import RecordingResponse
from handretarget.server.registry import RobotRegistry
from handretarget.server.settings import Settings
from tests.cli.running import run_main

VIDEO = Path(__file__).resolve().parents[2] / ".." / "shared" / "fixtures" / "human_hand_video.mp4"
N_FRAMES = 12


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> tuple[Path, dict]:
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    root = tmp_path_factory.mktemp("data") / "recordings"  # laid out as a server's data directory
    code, out, err = run_main(
        "record", VIDEO, "-o", root, "--max-frames", N_FRAMES, "--task", "wave", "--operator", "ada"
    )
    assert code == 0, err
    assert f"{N_FRAMES} frames recorded" in err
    return root, json.loads(out)


def test_a_video_becomes_one_closed_episode_of_every_frame(recorded, right_retargeter):
    root, info = recorded
    assert (info["robot"], info["operator"], info["frames"], info["stopped_by"]) == ("allegro_right", "ada", N_FRAMES,
                                                                                     "stop")  # fmt: skip
    (episode,) = info["episodes"]
    assert (episode["task"], episode["closed_by"], episode["frames"]) == ("wave", "stop", N_FRAMES)
    assert RecordingStore(root).info(info["id"]).source == f"video {VIDEO.resolve()}"  # in the file, not the body
    with RecordingStore(root).reader(info["id"]) as rec:
        frames = list(rec.frames(0))
    assert [f.client_seq for f in frames] == list(range(N_FRAMES))
    assert [f.t for f in frames] == [i / 30 for i in range(N_FRAMES)]
    first = cv2.imdecode(np.frombuffer(frames[0].image, np.uint8), cv2.IMREAD_COLOR)
    assert first.shape == (720, 1280, 3) and frames[0].image_size == (1280, 720)
    assert sum(f.qpos is not None for f in frames) >= N_FRAMES - 1  # MediaPipe sees the hand in every frame
    right_retargeter.reset()  # the recorded command is the streaming answer to the recorded hand
    for f in frames:
        if f.qpos is None:
            assert f.reason and f.solver is None
            continue
        assert f.human.kind == "keypoints" and f.human.frame == "world"
        expected = right_retargeter.retarget(f.human.values, frame="world", timestamp=f.t)
        assert f.qpos.tobytes() == expected.qpos.tobytes()
        assert (f.solver.converged, f.solver.iterations) == (expected.converged, expected.iterations)


def test_recordings_lists_what_record_wrote(recorded):
    root, info = recorded
    code, out, _ = run_main("recordings", root)
    assert code == 0
    (listed,) = json.loads(out)["recordings"]
    assert listed == info


def test_record_prints_what_get_recording_answers_and_recordings_what_the_list_route_does(recorded):
    root, info = recorded
    assert sorted(info) == sorted(RecordingResponse.model_fields) and "source" not in info
    assert (info["state"], info["session"], info["episode"], info["stopped_reason"]) == ("stopped", None, None, None)
    app = create_app(Settings(preload=(), data_dir=root.parent), robots=RobotRegistry(), detector_factory=None)
    with TestClient(app) as client:
        assert client.get(f"/v1/recordings/{info['id']}").json() == info
        listed = client.get("/v1/recordings").json()
    _, out, _ = run_main("recordings", root)
    assert json.loads(out) == listed


def test_recordings_shows_one_a_writer_holds_as_recording_in_its_open_episode(tmp_path):
    store = RecordingStore(tmp_path)
    writer = store.create(RecordingMeta(robot="allegro_right", joint_names=["j"], config=config_json({"n": 1})))
    try:
        writer.begin_episode("first")
        writer.begin_episode("second")  # closes the first
        _, out, _ = run_main("recordings", tmp_path)
    finally:
        writer.close()
    (live,) = json.loads(out)["recordings"]
    assert (live["state"], live["episode"], live["session"], live["stopped"]) == ("recording", 1, None, None)
    _, out, _ = run_main("recordings", tmp_path)
    (closed,) = json.loads(out)["recordings"]
    assert (closed["state"], closed["episode"], closed["stopped_by"]) == ("stopped", None, "stop")


def test_unreadable_inputs_exit_2(tmp_path):
    code, _, err = run_main("record", tmp_path / "missing.mp4", "-o", tmp_path / "rec")
    assert code == 2 and "no such file" in err and not (tmp_path / "rec").exists()
    code, _, err = run_main("recordings", tmp_path / "nowhere")
    assert code == 2 and "no such directory" in err
