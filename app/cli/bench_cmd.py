"""``handretarget bench``: streaming latency, batch throughput and quality, as one JSON object on stdout."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from handretarget.cli.io import default_input, read_keypoints
from handretarget.cli.options import add_config, add_keypoint_options, keypoint_kwargs, positive_int
from handretarget.cli.runs import run_stream
from handretarget.quality import quality_metrics
from handretarget.retarget.vector import Retargeter

BATCH_RUNS = 3  # the median of three damps a one-off stall (page faults, another process) without taking long
DEFAULT_THREADS = 2  # what a small service container gets; set explicitly so numbers compare across machines


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time and score the retargeter; prints one JSON object",
        description="Streaming per-frame latency (p50/p99), batch throughput (median of 3 runs; independent "
        "frames, and the input as a sequence of warm-started runs) and quality metrics for the paths, after "
        "one untimed warm-up solve per path. Default input: the shared "
        "recording, else the generated sequences.",
    )
    p.add_argument("--input", metavar="FILE", help="keypoints, .npz or .json (default: built-in input)")
    add_config(p)
    add_keypoint_options(p, frame_default=None)
    p.add_argument("--threads", type=positive_int, default=DEFAULT_THREADS, help="torch CPU threads (default: 2)")
    p.set_defaults(run=run)


def load_bench_input(path: str | None, frame: str | None) -> tuple[np.ndarray, str, str]:
    """(keypoints (T, 21, 3), frame, description) of ``--input`` or of the built-in input."""
    if path is None:
        inp = default_input()
        return inp.keypoints, frame or inp.frame or "world", inp.description
    return read_keypoints(path), frame or "world", f"file {path}"


def benchmark(r: Retargeter, keypoints: np.ndarray, kwargs: dict) -> dict:
    """Both paths over ``keypoints``; times from time.perf_counter, qualities in the human wrist frame."""
    p_wrist = r.to_wrist_keypoints(keypoints, **kwargs)[0]
    # One untimed solve per path first: the first call loads the compiled kernels, a cost later frames never pay.
    r.retarget(keypoints[0], **kwargs)
    r.retarget_batch(keypoints[:1], **kwargs)
    r.retarget_batch(keypoints[:2], sequence=True, **kwargs)
    stream, seconds = run_stream(r, keypoints, **kwargs)  # resets first, so the warm-up leaves no trace

    def timed(**extra):
        runs = []
        for _ in range(BATCH_RUNS):
            start = time.perf_counter()
            out = r.retarget_batch(keypoints, **kwargs, **extra)
            runs.append(time.perf_counter() - start)
        return out, float(len(keypoints) / np.median(runs))

    batch, batch_fps = timed()
    sequence, sequence_fps = timed(sequence=True)
    ms = seconds * 1e3
    return {
        "stream": {
            "p50_ms": float(np.percentile(ms, 50)),
            "p99_ms": float(np.percentile(ms, 99)),
            "converged_share": float(stream.converged.mean()),
            "quality": quality_metrics(r, p_wrist, stream.qpos),
            "sim": _sim_check(r, stream.qpos),
        },
        "batch": {
            "frames_per_s": batch_fps,
            "runs": BATCH_RUNS,
            "mean_iterations": float(batch.iterations.mean()),
            "converged_share": float(batch.converged.mean()),
            "quality": quality_metrics(r, p_wrist, batch.qpos),
            "sim": _sim_check(r, batch.qpos),
        },
        "batch_sequence": {  # retarget_batch(sequence=True): the input as a recording, warm-started runs
            "frames_per_s": sequence_fps,
            "runs": BATCH_RUNS,
            "mean_iterations": float(sequence.iterations.mean()),
            "converged_share": float(sequence.converged.mean()),
            "quality": quality_metrics(r, p_wrist, sequence.qpos),
        },
    }


def _sim_check(r: Retargeter, qpos: np.ndarray) -> dict:
    """The PyBullet check's totals (self-collision frames, limits, tracking) for one output trajectory."""
    from handretarget.sim.check import check_trajectory  # pybullet prints a banner on import: only when needed

    config = r.config
    summary = check_trajectory(
        config.urdf, r.joint_names, qpos, r.lower, r.upper, config.sim, held=config.held
    ).summary()
    summary.pop("colliding_pairs_max_depth_mm")
    return summary


def run(args: argparse.Namespace) -> int:
    torch.set_num_threads(args.threads)
    keypoints, frame, description = load_bench_input(args.input, args.frame)
    r = Retargeter.load(args.config)
    kwargs = keypoint_kwargs(args, frame)
    figures = benchmark(r, keypoints, kwargs)
    report = {
        "input": {"source": description, "frames": int(len(keypoints)), "frame": frame, "landmarks": args.landmarks},
        "config": r.config.name,
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        **figures,
    }
    print(json.dumps(report, indent=2))
    return 0
