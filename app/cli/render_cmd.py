"""``handretarget render IN.npz -o OUT.mp4`` and ``handretarget plot IN.npz -o OUT.png``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
from tqdm import tqdm

from handretarget.cli.io import read_trajectory_for
from handretarget.cli.options import add_config
from handretarget.errors import InvalidInput
from handretarget.retarget.mappers import load_mapper_config
from handretarget.robot.urdf import read_urdf_limits


def add_parser(sub) -> None:
    for name, what, suffix in (("render", "an MP4 of the simulated hand", ".mp4"), ("plot", "a PNG plot", ".png")):
        p = sub.add_parser(name, help=f"a joint trajectory → {what}", description=f"IN.npz as written by "
                           f"'handretarget retarget' (qpos, joint_names) → {what}.")  # fmt: skip
        p.add_argument("input", metavar="IN.npz")
        p.add_argument("-o", "--output", required=True, metavar=f"OUT{suffix}")
        p.add_argument("--fps", type=float, default=30.0, help="frame rate of the trajectory (default 30)")
        add_config(p)
        if name == "render":
            p.add_argument("--size", type=int, default=480, help="image width and height in pixels (default 480)")
        p.set_defaults(run=run_render if name == "render" else run_plot)


def _trajectory(args: argparse.Namespace):
    config = load_mapper_config(args.config)
    return read_trajectory_for(args.input, config), config


def run_render(args: argparse.Namespace) -> int:
    from handretarget.sim.render import HandRenderer  # pybullet prints a banner on import: only when needed

    qpos, config = _trajectory(args)
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter.fourcc(*"mp4v"), args.fps, (args.size, args.size))
    if not writer.isOpened():
        raise InvalidInput(f"{out}: cannot write a video there")
    with HandRenderer.from_config(config, args.size, args.size) as renderer:
        for rgb in tqdm(renderer.render_all(qpos), total=len(qpos), desc="render", unit="frame", file=sys.stderr):
            writer.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    writer.release()
    print(f"handretarget: rendered {len(qpos)} frames to {out}", file=sys.stderr)
    return 0


def run_plot(args: argparse.Namespace) -> int:
    from handretarget.sim.plot import plot_trajectory  # matplotlib takes a second to import

    qpos, config = _trajectory(args)
    lower, upper = read_urdf_limits(config.urdf, config.joint_names)
    path = plot_trajectory(args.output, qpos, config.joint_names, lower, upper, fps=args.fps)
    print(f"handretarget: plotted {qpos.shape[1]} joints over {len(qpos)} frames to {path}", file=sys.stderr)
    return 0
