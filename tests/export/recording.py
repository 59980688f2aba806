"""A small recording to export, written with the store's writer: two closed episodes (two tasks) of camera
frames at 10 Hz with JPEGs of a moving square, keypoints and random float64 commands, one frame without a
command in each (or the same without images)."""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handretarget.cli.main import main
from handretarget.record import FrameRecord, HumanInput, RecordingMeta, RecordingStore, SolverStatus, config_json

JOINTS = [f"joint_{i}.0" for i in range(16)]
WIDTH, HEIGHT = 64, 48
DT = 0.1  # s between frames: 10 fps
TASKS = ["pick up the red cube", "place it"]
LENGTHS = [7, 5]  # frames per episode, the one without a command included
NO_COMMAND = 2  # the seq in each episode of the frame without a command


@dataclass
class Recorded:
    store: RecordingStore
    id: str
    frames: dict[int, list[FrameRecord]] = field(default_factory=dict)  # episode → frames as written

    @property
    def directory(self) -> Path:
        return self.store.root / self.id


def picture(k: int) -> np.ndarray:
    """(H, W, 3) uint8 RGB: a gradient with a square that moves with k, distinct per frame."""
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH]
    rgb = np.stack([x * 4, y * 5, np.full_like(x, 40 + 10 * k)], axis=-1).astype(np.uint8)
    rgb[10:26, 4 + 3 * k : 20 + 3 * k] = (250, 250, 30)
    return rgb


def jpeg(rgb: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    return data.tobytes()


def decode(data: bytes) -> np.ndarray:
    return cv2.cvtColor(cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def episode_frames(rng: np.random.Generator, n: int, t0: float, k0: int, images: bool) -> list[FrameRecord]:
    frames = []
    for i in range(n):
        common = {"timestamp": t0 + i * DT, "t": i * DT, "client_seq": i,
                  "image": jpeg(picture(k0 + i)) if images else None,
                  "image_size": (WIDTH, HEIGHT) if images else None}  # fmt: skip
        if i == NO_COMMAND:
            frames.append(FrameRecord(**common, reason="no hand detected"))
            continue
        frames.append(FrameRecord(**common, human=HumanInput(kind="keypoints", values=rng.normal(size=(21, 3)),
                                  frame="world"), qpos=rng.normal(size=len(JOINTS)),
                                  solver=SolverStatus(converged=True, cost=0.1, iterations=5, ms=1.0)))  # fmt: skip
    return frames


def make_recording(store: RecordingStore, *, images: bool = True, seed: int = 0) -> Recorded:
    rng = np.random.default_rng(seed)
    meta = RecordingMeta(robot="allegro_right", joint_names=JOINTS, config=config_json({"name": "allegro_right"}),
                         operator="ada", source="test")  # fmt: skip
    w = store.create(meta)
    rec = Recorded(store, w.id)
    k = 0
    for index, (task, n) in enumerate(zip(TASKS, LENGTHS, strict=True)):
        assert w.begin_episode(task) == index
        rec.frames[index] = episode_frames(rng, n, 1000.0 + 10 * index, k, images)
        w.append(rec.frames[index])
        k += n
    w.close()
    return rec


def run_cli(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def commanded(frames: list[FrameRecord]) -> list[FrameRecord]:
    return [f for f in frames if f.qpos is not None]
