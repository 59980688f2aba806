"""Per-frame streaming time of the joint, Cartesian and hybrid mappers from their inputs: p50 and p99.

    .venv/bin/python bench/mapper_rate.py [--frames 2000]

Inputs: a glove stream (random raw counts → HandState), an exoskeleton stream (a simulated operator's
fingertip poses → reconstruction → HandState) and a keypoint stream (the parametric hand near rest, 1 mm of
noise, world frame → the wrist frame and the fitted joint angles); the time covers the input's conversion
and the mapper's step (for the Cartesian and hybrid ones, deriving the fingertip poses in {B3} and the IK).
The glove counts are random frame to frame, so the IK's warm starts are the worst a stream gives.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.human.glove import Glove, GloveCalibration
from handretarget.human.hand_model import HumanHandModel
from handretarget.retarget.mappers import load_mapper


def timed(fn, items) -> dict:
    fn(items[0])  # warm-up
    t = []
    for x in items:
        start = time.perf_counter()
        fn(x)
        t.append(time.perf_counter() - start)
    ms = np.array(t) * 1e3
    return {"p50_ms": round(float(np.percentile(ms, 50)), 4), "p99_ms": round(float(np.percentile(ms, 99)), 4)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=2000)
    args = parser.parse_args()
    glove = Glove(GloveCalibration.load("cyberglove_18"))
    raw = np.random.default_rng(0).uniform(30, 220, (args.frames, 18))
    op = SimulatedOperator(0)
    rec = Reconstructor(calibrate({d: op.sweep(d, 90.0, noise_m=0.0005) for d in TRACKED}))
    motion = op.motion(args.frames)
    poses = op.frames(motion, 0.0005, 0.5)
    model = HumanHandModel()
    q = model.clip(model.rest_pose() + np.random.default_rng(1).normal(0.0, 0.2, (args.frames, 20)))
    keypoints = model.keypoints(q) + np.random.default_rng(2).normal(0.0, 0.001, (args.frames, 21, 3))
    out = {}
    for config in ("allegro_right_joint", "allegro_right_cartesian", "allegro_right_hybrid"):
        session = load_mapper(config).new_session()
        out[config] = {
            "glove": timed(lambda r, s=session: s.retarget(glove.state(r)), raw),
            "exoskeleton": timed(lambda p, s=session: s.retarget(rec.state(p)), poses),
            "keypoints": timed(lambda k, s=session: s.retarget(k, frame="world"), keypoints),
        }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
