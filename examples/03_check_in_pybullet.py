"""Retarget a short motion and check the joint trajectory on the simulated hand (PyBullet) before it would
go to hardware: which frames make two links collide, whether any joint leaves its limits, and how far
position control lags the commands at the recording's frame rate.

    .venv/bin/python examples/03_check_in_pybullet.py [--motion pinch|open_close|wave] [--frames 120]

On ``pinch`` the thumb tip meets the index tip (around frames 59-60 of the fixture) with the pinch-first
config this example takes by default (``allegro_right_pinch``, docs/configs.md), so the check reports that
pair around those frames: a contact the grasp wants, shown here to read the report by. The same check is
``handretarget check qpos.npz`` and ``POST /v1/check``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from handretarget import Retargeter
from handretarget.sim.check import check_trajectory

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "synthetic_sequences.npz"


def spans(frames: list[int]) -> str:
    """[3, 4, 5, 9] → '3-5, 9'."""
    out: list[list[int]] = []
    for f in frames:
        if out and f == out[-1][1] + 1:
            out[-1][1] = f
        else:
            out.append([f, f])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in out) or "none"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--motion", default="pinch", choices=("open_close", "pinch", "wave"))
    parser.add_argument("--frames", type=int, default=120, help="the motion's first N frames")
    parser.add_argument("--config", default="allegro_right_pinch")
    args = parser.parse_args()

    with np.load(FIXTURE) as data:
        kp = data[args.motion][: args.frames]  # (T, 21, 3) wrist frame
    r = Retargeter.load(args.config)
    qpos = r.retarget_batch(kp, frame="wrist", sequence=True).qpos  # (T, N)
    report = check_trajectory(r.config.urdf, r.joint_names, qpos, r.lower, r.upper, r.config.sim)
    summary = report.summary()

    print(f"frames: {summary['frames']}")
    colliding = [i for i, f in enumerate(report.frames) if f.collisions]
    print(f"self-collision frames: {summary['self_collision_frames']} ({spans(colliding)})")
    for pair, depth_mm in summary["colliding_pairs_max_depth_mm"].items():
        print(f"  pair {pair.replace('|', ' ')}: max depth {depth_mm:.2f} mm")
    print(f"limit violation frames: {summary['limit_violation_frames']}")
    print(f"min limit margin rad: {summary['min_limit_margin_rad']:.4f}")
    tracking = summary["tracking_error_rad"]
    print(f"tracking error rad: median {tracking['median']:.4f} max {tracking['max']:.4f}")


if __name__ == "__main__":
    main()
