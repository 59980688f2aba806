"""A video's frames → the hand MediaPipe saw in each and the robot's answer, and those rows as the arrays
``handretarget video`` writes (``handretarget record``, ``live`` and ``dataset`` share ``track``).

Every frame keeps its row, hand or not, so row t is frame t of the video. Frames are retargeted on a stream
(``handretarget.stream.Stream``: warm-started, as a live camera would be, and published to its outputs);
where no usable hand is seen, ``qpos`` holds the last command (NaN before the first detection: there is
nothing to hold yet).
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from handretarget.retarget.mappers import Mapper
from handretarget.stream import NO_HAND, Seen, Stream
from handretarget.vision.images import encode_jpeg

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Tracked:
    """One video frame and what the stream made of it."""

    index: int
    rgb: np.ndarray  # (H, W, 3) uint8
    seen: Seen


def track(frames, stream: Stream, robot: str | None, fps: float) -> Iterator[Tracked]:
    """Detect in every frame and retarget ``robot`` on ``stream`` where the hand suits it (``robot`` None:
    detect only, nothing published). A hand of the other side is warned about once, a hand that could not be
    retargeted each time."""
    stream.reset()
    follows = None if robot is None else stream.mapper(robot).config.hand
    warned_side = False
    for index, rgb in enumerate(frames):
        if robot is None:
            start = time.perf_counter()
            found = stream.detector().detect(rgb)
            seen = Seen(found, None, NO_HAND if found is None else None, (time.perf_counter() - start) * 1e3)
        else:
            seen = stream.see(robot, rgb, image=functools.partial(encode_jpeg, rgb), t=index / fps if fps > 0 else None,
                              seq=index)  # fmt: skip
            det = seen.detection
            if det is not None and det.handedness != follows and not warned_side:
                log.warning("frame %d: a %s hand, but config %r follows a %s hand; such frames are not retargeted",
                            index, det.handedness, robot, follows)  # fmt: skip
                warned_side = True
            elif seen.result is None and det is not None and det.handedness == follows:
                log.warning("frame %d: not retargeted: %s", index, seen.reason)
        yield Tracked(index, rgb, seen)


def process_frames(frames, stream: Stream, robot: str | None, fps: float, side=None) -> dict[str, list]:
    """``track`` every frame into one entry per frame in each list. ``side``: a SideBySideWriter that gets
    every frame with its keypoints and the command (held if none)."""
    keys: tuple[str, ...] = ("detected", "world", "image", "hand", "score", "detect_ms", "size")
    keys += ("retargeted", "qpos", "cost", "iterations", "converged", "retarget_ms")
    rows: dict[str, list] = {k: [] for k in keys}
    held = None
    for f in track(frames, stream, robot, fps):
        det, res = f.seen.detection, f.seen.result
        rows["detect_ms"].append(f.seen.detect_ms)
        rows["size"].append(f.rgb.shape[1::-1])  # (width, height)
        rows["detected"].append(det is not None)
        rows["world"].append(None if det is None else det.p_world)
        rows["image"].append(None if det is None else det.p_image)
        rows["hand"].append("" if det is None else det.handedness)
        rows["score"].append(np.nan if det is None else det.score)
        rows["retargeted"].append(res is not None)
        rows["retarget_ms"].append(f.seen.solve_ms)
        rows["qpos"].append(None if res is None else res.qpos)
        rows["cost"].append(np.nan if res is None else res.cost)
        rows["iterations"].append(0 if res is None else res.iterations)
        rows["converged"].append(res is not None and res.converged)
        held = res.qpos if res is not None else held
        if side is not None:
            side.write(f.rgb, None if det is None else det.p_image, held)
    return rows


def stack_rows(rows: dict[str, list], fps: float, r: Mapper | None) -> dict[str, np.ndarray]:
    """``process_frames``'s lists → the arrays ``handretarget video`` writes (``r`` None: detection only)."""
    T = len(rows["detected"])
    nan_hand = np.full((21, 3), np.nan)
    out = {
        "detected": np.array(rows["detected"], dtype=bool),
        "keypoints_world": np.stack([nan_hand if p is None else p for p in rows["world"]]),
        "keypoints_image": np.stack([nan_hand if p is None else p for p in rows["image"]]),
        "handedness": np.array(rows["hand"], dtype=str),
        "score": np.array(rows["score"], dtype=np.float64),
        "detect_ms": np.array(rows["detect_ms"], dtype=np.float64),
        "fps": np.float64(fps),
        "image_size": np.array(rows["size"][0], dtype=np.int64),  # (width, height) of the first frame
    }
    if r is None:
        return out
    qpos = np.full((T, len(r.joint_names)), np.nan)
    last = None
    for t, q in enumerate(rows["qpos"]):
        last = q if q is not None else last
        if last is not None:
            qpos[t] = last  # a frame without a retargeted hand holds the last command
    out.update(
        qpos=qpos,
        retargeted=np.array(rows["retargeted"], dtype=bool),
        converged=np.array(rows["converged"], dtype=bool),
        cost=np.array(rows["cost"], dtype=np.float64),
        iterations=np.array(rows["iterations"], dtype=np.int64),
        retarget_ms=np.array(rows["retarget_ms"], dtype=np.float64),
        joint_names=np.array(r.joint_names, dtype=str),
    )
    return out
