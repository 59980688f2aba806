"""``handretarget video IN.mp4 -o OUT.npz``: a video → MediaPipe keypoints and a joint trajectory, per frame.

Every frame keeps its row, hand or not, so row t is frame t of the video. Frames are retargeted on the
streaming path (warm-started, as a live camera would be); where no usable hand is seen, ``qpos`` holds the
last command, because holding is what a robot should do when the hand drops out of view (NaN before the
first detection: there is nothing to hold yet).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from app.cli.options import add_config, positive_int
from app.errors import InvalidInput
from app.retarget.base import RetargetResult
from app.retarget.mappers import Mapper, load_mapper
from app.vision.detector import Detection, HandDetector
from app.vision.factory import make_detector

log = logging.getLogger(__name__)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "video",
        help="detect the hand in every frame of a video (MediaPipe) and retarget it",
        description="OUT.npz, one row per frame: detected, keypoints_world (metres), keypoints_image "
        "(normalised), handedness, score, detect_ms, fps, image_size; unless --keypoints-only also qpos "
        "(the last command held where no hand is retargeted, NaN before the first), retargeted, converged, "
        "cost, iterations, retarget_ms, joint_names.",
    )
    p.add_argument("input", metavar="IN", help="a video file cv2 can read (e.g. .mp4)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.npz", help="where to write the arrays")
    add_config(p)
    p.add_argument("--mirrored", action="store_true", help="the video is a mirrored (selfie) view")
    p.add_argument("--keypoints-only", action="store_true", help="detect only; no retargeting, no qpos")
    p.add_argument("--max-frames", type=positive_int, metavar="N", help="stop after the first N frames")
    p.add_argument(
        "--render", metavar="OUT.mp4", help="also write each frame with its keypoints beside the robot hand"
    )
    p.set_defaults(run=run)


def open_video(path: str | Path) -> tuple[cv2.VideoCapture, float, int]:
    """(capture, fps (0 when unknown), frame count as the container states it, or 0)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InvalidInput(f"{path}: not a readable video")
    return cap, float(cap.get(cv2.CAP_PROP_FPS) or 0.0), int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)


def read_frames(cap: cv2.VideoCapture, max_frames: int | None) -> Iterator[np.ndarray]:
    """(H, W, 3) uint8 RGB frames until the video ends or ``max_frames`` have been read."""
    n = 0
    while max_frames is None or n < max_frames:
        ok, bgr = cap.read()
        if not ok:
            return
        n += 1
        yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def run(args: argparse.Namespace) -> int:
    cap, fps, n_stated = open_video(args.input)  # before loading the robot, so a bad file fails fast
    side = None
    try:
        r = None if args.keypoints_only else load_mapper(args.config)
        total = min(n_stated, args.max_frames or n_stated) or None
        frames = tqdm(read_frames(cap, args.max_frames), total=total, unit="frame", desc="video")
        if args.render and r is None:
            raise InvalidInput("--render needs the joint trajectory: drop --keypoints-only")
        if args.render:
            from app.sim.render import HandRenderer, SideBySideWriter  # pybullet only when asked for

            side = SideBySideWriter(args.render, HandRenderer.from_config(r.config), fps)
        with make_detector("mediapipe", static_image_mode=False, mirrored=args.mirrored) as detector:
            rows = _process(frames, detector, r, fps, side)
    finally:
        cap.release()
        if side is not None:
            side.close()
            side.renderer.close()
    if not rows["detected"]:
        raise InvalidInput(f"{args.input}: no frames could be read")
    arrays = _stack(rows, fps, r)
    path = Path(args.output)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:  # a file object, so numpy does not append a second .npz
        np.savez(f, **arrays)
    print(_summary(arrays, path), file=sys.stderr)
    return 0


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


def _process(frames, detector: HandDetector, r: Mapper | None, fps: float, side=None) -> dict[str, list]:
    """``track`` every frame into one entry per frame in each list. ``side``: a SideBySideWriter that gets
    every frame with its keypoints and the command (held if none)."""
    keys = ("detected", "world", "image", "hand", "score", "detect_ms", "size")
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


def _stack(rows: dict[str, list], fps: float, r: Mapper | None) -> dict[str, np.ndarray]:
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


def _summary(arrays: dict[str, np.ndarray], path: Path) -> str:
    T, detected = len(arrays["detected"]), arrays["detected"]
    parts = [f"{T} frames", f"{detected.mean():.1%} with a hand", f"detect p50 {np.median(arrays['detect_ms']):.1f} ms"]
    if "retargeted" in arrays:
        done = arrays["retargeted"]
        p50 = f"{np.median(arrays['retarget_ms'][done]):.2f} ms" if done.any() else "n/a"
        parts += [f"{int(done.sum())} retargeted", f"retarget p50 {p50}"]
    return f"handretarget: {', '.join(parts)}, wrote {path}"
