"""A video's frames → the hand MediaPipe saw in each and the robot's answer, and those rows as the arrays
``handretarget video`` writes (``handretarget record``, ``live`` and ``dataset`` share ``track``).

Every frame keeps its row, hand or not, so row t is frame t of the video. Frames are retargeted on the
streaming path (warm-started, as a live camera would be); where no usable hand is seen, ``qpos`` holds the
last command (NaN before the first detection: there is nothing to hold yet).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.retarget.base import RetargetResult
from handretarget.retarget.mappers import Mapper
from handretarget.vision.detector import Detection, HandDetector

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Tracked:
    """One video frame: the hand seen in it and, where it suits the config, the robot's answer."""

    index: int
    rgb: np.ndarray  # (H, W, 3) uint8
    detection: Detection | None
    detect_ms: float
    result: RetargetResult | None  # None: no hand, another side's hand, or one that could not be retargeted
    retarget_ms: float  # NaN where not retargeted


def track(frames, detector: HandDetector, r: Mapper | None, fps: float) -> Iterator[Tracked]:
    """Detect in every frame and retarget, on the streaming path, where the hand suits the config (``r`` None:
    detect only). A hand of the other side is warned about once."""
    if r is not None:
        r.reset()
    warned_side = False
    for t, rgb in enumerate(frames):
        start = time.perf_counter()
        det = detector.detect(rgb)
        detect_ms = (time.perf_counter() - start) * 1e3
        res, ms = None, np.nan
        if det is not None and r is not None:
            if det.handedness != r.config.hand:
                if not warned_side:
                    log.warning(
                        "frame %d: a %s hand, but config %r follows a %s hand; such frames are not retargeted",
                        t, det.handedness, r.config.name, r.config.hand,
                    )
                    warned_side = True
            else:
                start = time.perf_counter()
                try:
                    res = r.retarget(det.p_world, frame="world", timestamp=t / fps if fps > 0 else None)
                    ms = (time.perf_counter() - start) * 1e3
                except InvalidInput as exc:  # a degenerate palm from the detector: skip the frame, say so
                    log.warning("frame %d: not retargeted: %s", t, exc)
        yield Tracked(t, rgb, det, detect_ms, res, ms)


def process_frames(frames, detector: HandDetector, r: Mapper | None, fps: float, side=None) -> dict[str, list]:
    """``track`` every frame into one entry per frame in each list. ``side``: a SideBySideWriter that gets
    every frame with its keypoints and the command (held if none)."""
    keys: tuple[str, ...] = ("detected", "world", "image", "hand", "score", "detect_ms", "size")
    keys += ("retargeted", "qpos", "cost", "iterations", "converged", "retarget_ms")
    rows: dict[str, list] = {k: [] for k in keys}
    held = None
    for f in track(frames, detector, r, fps):
        det, res = f.detection, f.result
        rows["detect_ms"].append(f.detect_ms)
        rows["size"].append(f.rgb.shape[1::-1])  # (width, height)
        rows["detected"].append(det is not None)
        rows["world"].append(None if det is None else det.p_world)
        rows["image"].append(None if det is None else det.p_image)
        rows["hand"].append("" if det is None else det.handedness)
        rows["score"].append(np.nan if det is None else det.score)
        rows["retargeted"].append(res is not None)
        rows["retarget_ms"].append(f.retarget_ms)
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
