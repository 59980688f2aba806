"""Find the grasp suite's per-grasp-type placement offsets on calibration objects that are not in the suite.

For each grasp type, one calibration object (power: a 6 cm sphere; tripod: a 4 cm sphere; pinch: a 2.5 cm
cylinder standing 8 cm tall), a grid of offsets added to the planned grasp centre (base frame: x into the
palm's normal, y toward the index side, z along the fingers), a few seeded trials each; prints the success
count per offset, best first. The chosen offsets go into GRASP_OFFSETS_M (app/experiments/grasp.py).

    .venv/bin/python bench/grasp_calibration.py [--trials 3] [--step 0.01]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.experiments.grasp import TASKS, GraspSuite  # noqa: E402
from app.human import grasp_demo  # noqa: E402
from app.sim.objects import ObjectSpec, Part  # noqa: E402

CALIBRATION = {
    "power": ObjectSpec("calibration_sphere_6cm", (Part("sphere", (0.03,), (0.0, 0.0, 0.03)),), 0.1, 0.06, 0.03),
    "tripod": ObjectSpec("calibration_sphere_4cm", (Part("sphere", (0.02,), (0.0, 0.0, 0.02)),), 0.05, 0.04, 0.02),
    "pinch": ObjectSpec(
        "calibration_cylinder", (Part("cylinder", (0.0125, 0.08), (0.0, 0.0, 0.04)),), 0.03, 0.025, 0.07
    ),
}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--step", type=float, default=0.01, help="grid step (m); offsets -step, 0, +step per axis")
    p.add_argument("--grasps", default="power,tripod,pinch")
    p.add_argument("--synergy", help="power synergy to try, JSON 5×4 degrees (default: the generator's)")
    args = p.parse_args()
    base = GraspSuite.load()
    if args.synergy:
        grasp_demo.CLOSED["power"] = json.loads(args.synergy)
    report = {}
    for grasp in args.grasps.split(","):
        task = next(t for t in TASKS if t.grasp == grasp)
        rows = []
        for offset in itertools.product((-args.step, 0.0, args.step), repeat=3):
            suite = GraspSuite(base.r, offsets={grasp: offset})
            wins = sum(
                suite.trial(CALIBRATION[grasp], task, np.random.default_rng([seed, 99]), seed).success
                for seed in range(args.trials)
            )
            rows.append((wins, [round(x, 4) for x in offset]))
            print(grasp, offset, wins, file=sys.stderr, flush=True)
        rows.sort(key=lambda row: (-row[0], sum(abs(x) for x in row[1])))
        report[grasp] = [{"success": w, "of": args.trials, "offset_m": o} for w, o in rows[:5]]
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
