"""process_video in this process: the task's detector model and mirroring reach the detector it builds, and
every frame of the video gets its row (read ahead in a thread, which has ended when the video is done)."""

from __future__ import annotations

import threading

import cv2
import numpy as np
import pytest

from handretarget.dataset import worker
from handretarget.dataset.tasks import make_tasks
from tests.fakes import NoHand

N_FRAMES = 5


@pytest.mark.parametrize(("model", "complexity"), [("full", 1), ("lite", 0)])
def test_the_task_model_reaches_the_detector(tmp_path, monkeypatch, model, complexity):
    writer = cv2.VideoWriter(str(tmp_path / "dark.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (64, 48))
    for _ in range(N_FRAMES):
        writer.write(np.full((48, 64, 3), 20, np.uint8))
    writer.release()
    made = []

    def make_detector(kind, **options):
        made.append((kind, options))
        return NoHand(mirrored=options["mirrored"])

    monkeypatch.setattr(worker, "make_detector", make_detector)
    monkeypatch.setattr(worker, "prepare_process", lambda: None)  # keep this process's thread settings
    (task,) = make_tasks(tmp_path, tmp_path / "out", "npz", "allegro_right", mirrored=True, detector_model=model)
    summary = worker.process_video(task)
    assert summary["status"] == "done", summary["error"]
    assert (summary["frames"], summary["detected"]) == (N_FRAMES, 0)
    assert made == [("mediapipe", {"static_image_mode": False, "mirrored": True, "model_complexity": complexity})]
    assert not [t for t in threading.enumerate() if t.name == "read_frames"]
