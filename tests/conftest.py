"""Shared fixtures: data paths, the committed synthetic sequences, the shared recording, built retargeters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from app.human.hand_model import POSE_KINDS
from app.retarget.vector import Retargeter

# Small batched matrices gain nothing from intra-op threads, and on a 2-core machine shared with other jobs
# torch's spinning workers made a 120-frame batch solve take 10 s instead of 0.35 s.
torch.set_num_threads(1)

REPO_ROOT = Path(__file__).resolve().parents[1]
SYNTHETIC = REPO_ROOT / "fixtures" / "synthetic_sequences.npz"


def shared_path(*parts: str) -> Path:
    """A file under ``../shared`` (repo-relative); CI and developers have it, a fresh clone does not."""
    return Path(__file__).resolve().parents[1] / ".." / "shared" / Path(*parts)


SHARED_TRAJECTORY = shared_path("fixtures", "human_hand_right_wrist_frame.npz")


@pytest.fixture(scope="session")
def synthetic_sequences() -> dict[str, np.ndarray]:
    """{kind: (120, 21, 3)} right hand, metres, wrist frame, 0.5 mm keypoint noise (fixtures/README.md)."""
    with np.load(SYNTHETIC) as data:
        return {kind: data[kind] for kind in POSE_KINDS}


@pytest.fixture(scope="session")
def shared_trajectory() -> np.ndarray:
    """(621, 21, 3) a real right hand, metres, wrist frame; skips where ../shared is absent."""
    if not SHARED_TRAJECTORY.is_file():
        pytest.skip(f"shared recording absent: {SHARED_TRAJECTORY}")
    with np.load(SHARED_TRAJECTORY) as data:
        return data["keypoints"]


@pytest.fixture(scope="session")
def load_retargeter():
    """``load(name, backend)`` → one cached Retargeter per pair, shared by all tests: a streaming test must
    call ``reset()`` first or use ``new_session()``."""
    cache: dict[tuple[str, str], Retargeter] = {}

    def load(name: str = "allegro_right", backend: str = "auto") -> Retargeter:
        if (name, backend) not in cache:
            cache[name, backend] = Retargeter.load(name, backend=backend)
        return cache[name, backend]

    return load


@pytest.fixture(scope="session")
def right_retargeter(load_retargeter) -> Retargeter:
    return load_retargeter("allegro_right")


@pytest.fixture(scope="session")
def left_retargeter(load_retargeter) -> Retargeter:
    return load_retargeter("allegro_left")


def _read_video_frames(path) -> list:
    import cv2

    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    return frames


@pytest.fixture(scope="session")
def read_video():
    """``read_video(path)`` → every frame of a video file as OpenCV reads it (BGR): the tests' one reader."""
    return _read_video_frames
