"""``handretarget view FILE.npz``: a recorded trajectory in the browser viewer — the robot hand at each
frame's command, the human keypoints beside it, play, pause and scrub. Runs until Ctrl-C (or --max-seconds).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from handretarget.cli.options import add_config, port_int
from handretarget.retarget.mappers import load_mapper_config

DEFAULT_PORT = 8080


def add_parser(sub) -> None:
    p = sub.add_parser(
        "view",
        help="show a joint trajectory (.npz from video/retarget) in the browser viewer: play, pause, scrub",
        description="Serves the viewer on http://127.0.0.1:PORT/ (loopback only: it has no authentication; from "
        "another machine, ssh -L PORT:127.0.0.1:PORT). FILE.npz: qpos (T, N) and joint_names, as handretarget "
        "video or retarget write them; keypoints_world and fps are used where present.",
    )
    p.add_argument("input", metavar="FILE.npz", help="a trajectory: qpos, joint_names[, keypoints_world, fps]")
    add_config(p)
    p.add_argument("--video", metavar="IN.mp4", help="the video the trajectory came from: its frames in the panel")
    p.add_argument("--port", type=port_int, default=DEFAULT_PORT, help=f"viewer port (default {DEFAULT_PORT}; 0: any)")
    p.add_argument("--play", action="store_true", help="start playing at once")
    p.add_argument("--max-seconds", type=float, metavar="S", help="stop after S seconds (default: until Ctrl-C)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from handretarget.viewer.playback import Playback, read_trajectory, read_video_frames  # viser, pybullet: when used
    from handretarget.viewer.viewer import Viewer

    config = load_mapper_config(args.config)
    traj = read_trajectory(args.input, config.joint_names)  # bad input fails before a port is taken
    frames = read_video_frames(args.video, len(traj["qpos"])) if args.video else None
    viewer = Viewer(port=args.port)
    playback = None
    try:
        playback = Playback(viewer, config, traj["qpos"], keypoints=traj["keypoints"], fps=traj["fps"],
                            frames=frames, name=Path(args.input).name)  # fmt: skip
        if args.play:
            playback.play()
        print(json.dumps({"url": viewer.url, "frames": len(traj["qpos"]), "fps": traj["fps"]}), flush=True)
        print(f"handretarget view: {viewer.url} (Ctrl-C to stop)", file=sys.stderr, flush=True)
        deadline = None if args.max_seconds is None else time.monotonic() + args.max_seconds
        try:
            while deadline is None or time.monotonic() < deadline:
                time.sleep(0.2)
        except KeyboardInterrupt:
            pass
    finally:
        if playback is not None:
            playback.close()
        viewer.close()
    return 0
