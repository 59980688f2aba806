"""A real camera recording (``handretarget record`` of the shared video) exported as LeRobot: the video holds
each commanded frame close to its JPEG, at the video's own frame rate."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pyarrow.parquet as pq
import pytest

from handretarget.export.video import read_video
from handretarget.record import RecordingStore
from tests.conftest import shared_path
from tests.export.recording import decode, run_cli

VIDEO = shared_path("fixtures", "human_hand_video.mp4")
N_FRAMES = 8


def test_a_recorded_video_exports_at_its_own_rate(tmp_path):
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    code, out, err = run_cli("record", VIDEO, "-o", tmp_path / "rec", "--max-frames", N_FRAMES, "--task", "wave")
    assert code == 0, err
    recording_id = json.loads(out)["id"]
    code, out, err = run_cli("export", tmp_path / "rec" / recording_id, "--format", "lerobot", "-o", tmp_path / "ds")
    assert code == 0, err
    cap = cv2.VideoCapture(str(VIDEO))
    video_fps = cap.get(cv2.CAP_PROP_FPS)
    cap.release()
    info = json.loads((tmp_path / "ds/meta/info.json").read_text())
    assert info["fps"] == round(video_fps)

    with RecordingStore(tmp_path / "rec").reader(recording_id) as rec:
        frames = [f for f in rec.frames(0) if f.qpos is not None]
    assert frames, "the shared video should give commanded frames"
    data = pq.read_table(tmp_path / "ds/data/chunk-000/file-000.parquet")
    assert data.column("server_timestamp").to_pylist() == [f.timestamp for f in frames]
    video, _ = read_video(tmp_path / "ds/videos/observation.images.camera/chunk-000/file-000.mp4")
    assert len(video) == len(frames) == info["total_frames"]
    for v, f in zip(video, frames, strict=True):
        jpeg = decode(f.image)
        h, w = v.shape[:2]
        assert np.abs(v.astype(int) - jpeg[:h, :w].astype(int)).mean() < 3.0
