"""``handretarget check-config hand.yaml -o hand.png``: what a new vector config gets wrong, before it is used
(``handretarget.retarget.config_check``), and a picture of what it does (``handretarget.retarget.config_plot``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from handretarget.retarget.config_check import check_config, read_vector_config, retarget_fist


def add_parser(sub) -> None:
    p = sub.add_parser(
        "check-config",
        help="check a vector config for a robot hand and draw what it does",
        description="Loads what it can of the config (a movable joint nobody drives is a warning here, not a "
        "refusal) and warns, each with what to do, of frames that disagree (each finger's zero-pose direction "
        "against the human wrist frame as R_robot_human_rpy maps it), links without <inertial>, movable joints "
        "neither in joint_names nor held, fingertip points short of their finger's end, missing mesh files and "
        "link names the URDF lacks. Draws the robot at its zero pose and at the retargeted human fist, the human "
        "hand ×β over it. Warnings go to stderr, a JSON summary to stdout; exit 0 once checked, warnings or not.",
    )
    p.add_argument("config", metavar="CONFIG", help="a YAML path, or a config name from models/")
    p.add_argument("-o", "--output", metavar="hand.png", help="the picture (default: CONFIG's name + .png here)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from handretarget.retarget.config_plot import plot_config_check  # matplotlib takes a second to import

    config = read_vector_config(args.config)
    report = check_config(config)
    fist = retarget_fist(report)
    out = plot_config_check(Path(args.output or f"{Path(str(args.config)).stem}.png"), report, fist)
    for f in report.findings:
        print(f"handretarget: warning: {f.kind}: {f.message}\n    what to do: {f.fix}", file=sys.stderr)
    summary = report.summary() | {"picture": str(out)}
    if fist is not None:
        summary["fist"] = {"qpos": [round(float(q), 4) for q in fist["q"]], "cost": round(fist["cost"], 6),
                           "converged": fist["converged"]}  # fmt: skip
    print(json.dumps(summary))
    print(f"handretarget: {config.name}: {len(report.findings)} warning(s); picture {out}", file=sys.stderr)
    return 0
