"""``handretarget check IN.npz``: a joint trajectory → self-collisions, limit margins, tracking (JSON)."""

from __future__ import annotations

import argparse
import json

from handretarget.cli.io import read_trajectory_for
from handretarget.cli.options import add_config
from handretarget.errors import InvalidInput
from handretarget.retarget.mappers import load_mapper_config
from handretarget.robot.urdf import read_urdf_limits


def add_parser(sub) -> None:
    p = sub.add_parser(
        "check",
        help="check a joint trajectory in PyBullet",
        description="IN.npz as written by 'handretarget retarget' (qpos, joint_names). Prints JSON: totals and "
        "every frame whose commanded pose makes two links of the hand collide, with the pair and depth.",
    )
    p.add_argument("input", metavar="IN.npz", help="a joint trajectory")
    p.add_argument(
        "--object",
        action="append",
        default=[],
        metavar="NAME@X,Y,Z",
        help="a grasp-suite object fixed with its footprint centre at X,Y,Z (m, hand base frame); repeatable. "
        "The report then counts the frames touching it and the largest total normal force",
    )
    add_config(p)
    p.set_defaults(run=run)


def _object(text: str):
    """'apple@0.05,0,0.04' → (ObjectSpec, p_base (3,)); InvalidInput naming the problem otherwise."""
    import numpy as np

    from handretarget.sim.objects import object_spec

    name, sep, where = text.partition("@")
    try:
        p = np.array([float(v) for v in where.split(",")]) if sep else None
    except ValueError:
        p = None
    if p is None or p.shape != (3,) or not np.isfinite(p).all():
        raise InvalidInput(f"--object {text!r}: expected NAME@X,Y,Z with three finite numbers (m)")
    return object_spec(name), p


def run(args: argparse.Namespace) -> int:
    from handretarget.sim.check import check_trajectory  # pybullet prints a banner on import: only when needed

    config = load_mapper_config(args.config)
    qpos = read_trajectory_for(args.input, config)
    lower, upper = read_urdf_limits(config.urdf, config.joint_names)
    objects = [_object(text) for text in args.object]
    report = check_trajectory(
        config.urdf, config.joint_names, qpos, lower, upper, config.sim, objects, held=config.held
    )
    collisions = [
        {"frame": i, "pairs": [[c.link_a, c.link_b, round(c.depth * 1e3, 2)] for c in f.collisions]}
        for i, f in enumerate(report.frames)
        if f.collisions
    ]
    print(json.dumps({"input": str(args.input), "config": config.name, **report.summary(), "collisions": collisions}))
    return 0
