"""Speed of the exoskeleton reconstruction: fingertip poses of thumb, index, middle → the 20 joint angles.

    .venv/bin/python bench/exoskeleton.py [--frames 2000] [--rounds 5]

Prints JSON: the median over rounds of the per-frame time of one frame at a time (as a 1 kHz stream calls
it: validation, three IKs, the follow rule) and of a whole batch divided by its frames.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    op = SimulatedOperator(0)
    rec = Reconstructor(calibrate({d: op.sweep(d, 90.0, noise_m=0.0005) for d in TRACKED}))
    motion = op.motion(args.frames)
    poses = op.frames(motion, 0.0005, 0.5)
    rec.joint_angles(poses[:1])  # warm-up
    single, batch = [], []
    for _ in range(args.rounds):
        times = []
        for frame in poses:
            start = time.perf_counter()
            rec.joint_angles(frame)
            times.append(time.perf_counter() - start)
        single.append(np.median(times))
        start = time.perf_counter()
        rec.joint_angles(poses)
        batch.append((time.perf_counter() - start) / len(poses))
    print(json.dumps({
        "frames": args.frames,
        "rounds": args.rounds,
        "per_frame_streamed_ms": round(float(np.median(single)) * 1e3, 4),
        "per_frame_batched_ms": round(float(np.median(batch)) * 1e3, 5),
    }))  # fmt: skip


if __name__ == "__main__":
    main()
