"""``handretarget video IN.mp4 -o OUT.npz``: a video → MediaPipe keypoints and a joint trajectory, per frame.

Every frame keeps its row, hand or not, so row t is frame t of the video. Frames are retargeted on the
streaming path (warm-started, as a live camera would be); where no usable hand is seen, ``qpos`` holds the
last command, because holding is what a robot should do when the hand drops out of view (NaN before the
first detection: there is nothing to hold yet).
"""

from __future__ import annotations

import argparse
import sys
from contextlib import closing
from pathlib import Path

import numpy as np
from tqdm import tqdm

from handretarget.cli.options import add_config, add_video_options, tracking_detector
from handretarget.dataset.trajectory import process_frames, stack_rows
from handretarget.errors import InvalidInput
from handretarget.retarget.mappers import load_mapper
from handretarget.stream import Stream
from handretarget.vision.video_file import open_video, read_frames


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
    p.add_argument("--keypoints-only", action="store_true", help="detect only; no retargeting, no qpos")
    add_video_options(p, "the video")
    p.add_argument(
        "--render", metavar="OUT.mp4", help="also write each frame with its keypoints beside the robot hand"
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    cap, fps, n_stated = open_video(args.input)  # before loading the robot, so a bad file fails fast
    side = None
    try:
        r = None if args.keypoints_only else load_mapper(args.config)
        total = min(n_stated, args.max_frames or n_stated) or None
        if args.render:
            if r is None:
                raise InvalidInput("--render needs the joint trajectory: drop --keypoints-only")
            from handretarget.sim.render import HandRenderer, SideBySideWriter  # pybullet only when asked for

            side = SideBySideWriter(args.render, HandRenderer.from_config(r.config), fps)
        detector = tracking_detector(args)
        stream = Stream(None, detector=detector) if r is None else Stream.of(r, detector=detector)
        with closing(stream), closing(read_frames(cap, args.max_frames)) as source:  # reader ends before release
            frames = tqdm(source, total=total, unit="frame", desc="video")
            rows = process_frames(frames, stream, None if r is None else r.config.name, fps, side)
    finally:
        cap.release()
        if side is not None:
            side.close()
            side.renderer.close()
    if not rows["detected"]:
        raise InvalidInput(f"{args.input}: no frames could be read")
    arrays = stack_rows(rows, fps, r)
    path = Path(args.output)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:  # a file object, so numpy does not append a second .npz
        np.savez(f, **arrays)
    print(_summary(arrays, path), file=sys.stderr)
    return 0




def _summary(arrays: dict[str, np.ndarray], path: Path) -> str:
    T, detected = len(arrays["detected"]), arrays["detected"]
    parts = [f"{T} frames", f"{detected.mean():.1%} with a hand", f"detect p50 {np.median(arrays['detect_ms']):.1f} ms"]
    if "retargeted" in arrays:
        done = arrays["retargeted"]
        p50 = f"{np.median(arrays['retarget_ms'][done]):.2f} ms" if done.any() else "n/a"
        parts += [f"{int(done.sum())} retargeted", f"retarget p50 {p50}"]
    return f"handretarget: {', '.join(parts)}, wrote {path}"
