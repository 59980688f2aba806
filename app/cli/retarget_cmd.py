"""``handretarget retarget IN -o OUT.npz``: a keypoint file, or an input device's readings (.jsonl) → a joint
trajectory file."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace

import numpy as np

from handretarget.cli.io import read_keypoints, read_readings, write_result
from handretarget.cli.options import add_config, add_keypoint_options, keypoint_kwargs
from handretarget.cli.runs import CHUNK, run_batch, run_readings, run_stream
from handretarget.errors import InvalidInput
from handretarget.human.devices import DEVICES, DeviceOptions
from handretarget.retarget.limiter import limit_path, steps_over
from handretarget.retarget.mappers import load_mapper


def add_parser(sub) -> None:
    p = sub.add_parser(
        "retarget",
        help="retarget a keypoint file to joint angles",
        description="IN: .npz with array 'keypoints', or .json (a list, or an object with key 'keypoints'); "
        "(21, 3) or (T, 21, 3) metres, MediaPipe order. Or .jsonl: one reading of an input device a line, "
        f'{{"device": KIND, "reading": {{...}}, "t": s}} (KIND: {", ".join(DEVICES)}), streamed in order. '
        "OUT.npz: qpos, joint_names, cost, converged, iterations.",
    )
    p.add_argument("input", metavar="IN", help="keypoints (.npz, .json) or device readings (.jsonl)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.npz", help="where to write the joint trajectory")
    add_config(p)
    add_keypoint_options(p)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--stream",
        action="store_true",
        help=f"warm-started streaming solve frame by frame (default: independent batched solves, {CHUNK} a chunk)",
    )
    mode.add_argument(
        "--trajectory",
        action="store_true",
        help="the file as one recording: frames coupled by a smoothness term (objective.smoothness), for datasets",
    )
    p.add_argument(
        "--fps", type=float, metavar="F",
        help="the input's frame rate, the command limits' time step (and --stream's clock); default the config's "
        "filter rate_hz (30)",
    )  # fmt: skip
    p.add_argument(
        "--limit", action="store_true",
        help="apply the command limits to a batch or --trajectory answer too (a --stream is always limited)",
    )  # fmt: skip
    p.add_argument("--glove", default=DeviceOptions().glove, help="glove readings: the calibration (models/gloves/)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if str(args.input).lower().endswith(".jsonl"):
        return _run_readings(args)
    keypoints = read_keypoints(args.input)  # before loading the robot, so a bad file fails fast
    r = load_mapper(args.config)
    kwargs = keypoint_kwargs(args, args.frame)
    if args.fps is not None and not (math.isfinite(args.fps) and args.fps > 0):
        raise InvalidInput(f"--fps: {args.fps:g} is not a positive frame rate")
    fps = args.fps or r.config.filter.rate_hz
    t = np.arange(len(keypoints) if np.ndim(keypoints) == 3 else 1) / fps
    if args.trajectory:
        result = r.retarget_batch(keypoints, trajectory=True, **kwargs)
    elif args.stream:
        clock = {} if args.fps is None else {"t": t}
        result = run_stream(r, keypoints, **clock, **kwargs)[0]
    else:
        result = run_batch(r, keypoints, **kwargs)
    limiter = r.limiter()
    if limiter is not None and args.limit and not args.stream:
        result = replace(result, qpos=limit_path(limiter, result.qpos, t))
    path = write_result(args.output, r.joint_names, result)
    over = "limits off" if limiter is None else (
        f"{int(steps_over(result.qpos, t, r.velocity_limits[0], max_step_s=r.config.limits.max_step_s).sum())} "
        f"of {max(len(t) - 1, 0)} steps above the velocity limits at {fps:g} fps")  # fmt: skip
    print(f"handretarget: {len(result.qpos)} frames, {result.converged.mean():.1%} converged, {over}, wrote {path}",
          file=sys.stderr)  # fmt: skip
    return 0


def _run_readings(args: argparse.Namespace) -> int:
    if args.trajectory:
        raise InvalidInput("--trajectory: device readings are streamed in order; drop --trajectory")
    readings = read_readings(args.input)  # before loading the robot, so a bad file fails fast
    if readings.device not in DEVICES:
        raise InvalidInput(f"{args.input}: device {readings.device!r} is not one of {list(DEVICES)}")
    r = load_mapper(args.config)
    result = run_readings(r, readings, DeviceOptions(glove=args.glove))
    path = write_result(args.output, r.joint_names, result)
    print(f"handretarget: {len(result.qpos)} {readings.device} readings, {result.converged.mean():.1%} converged, "
          f"wrote {path}", file=sys.stderr)  # fmt: skip
    return 0
