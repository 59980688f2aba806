"""``handretarget bench``: streaming latency, batch throughput and quality, as one JSON object on stdout, or as
the Markdown table docs/benchmarks.md shows (``--markdown``)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable

import numpy as np
import torch

from handretarget.cli.io import default_input, read_keypoints
from handretarget.cli.markdown import Machine, table
from handretarget.cli.options import add_config, add_keypoint_options, keypoint_kwargs, positive_int
from handretarget.cli.runs import run_stream
from handretarget.quality import quality_metrics
from handretarget.retarget.base import BatchResult, Mapper
from handretarget.retarget.mappers import load_mapper
from handretarget.retarget.vector import Retargeter

BATCH_RUNS = 3  # the median of three damps a one-off stall (page faults, another process) without taking long
DEFAULT_THREADS = 2  # what a small service container gets; set explicitly so numbers compare across machines


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time and score a robot config's mapper; prints one JSON object",
        description="Streaming per-frame latency (p50/p99), batch throughput (median of 3 runs; independent "
        "frames, and the input as a sequence of warm-started runs) and quality metrics for the paths (null "
        "for a mapper without the vector mapper's target vectors), after one untimed warm-up solve per path. "
        "Default input: the shared recording, else the generated sequences.",
    )
    p.add_argument("--input", metavar="FILE", help="keypoints, .npz or .json (default: built-in input)")
    add_config(p)
    add_keypoint_options(p, frame_default=None)
    p.add_argument("--threads", type=positive_int, default=DEFAULT_THREADS, help="torch CPU threads (default: 2)")
    p.add_argument("--markdown", action="store_true", help="print the figures as a Markdown table instead, with "
                   "the machine, date and load they were measured at")  # fmt: skip
    p.set_defaults(run=run)


def load_bench_input(path: str | None, frame: str | None) -> tuple[np.ndarray, str, str]:
    """(keypoints (T, 21, 3), frame, description) of ``--input`` or of the built-in input."""
    if path is None:
        inp = default_input()
        return inp.keypoints, frame or inp.frame or "world", inp.description
    return read_keypoints(path), frame or "world", f"file {path}"


def scorer(r: Mapper, keypoints: np.ndarray, kwargs: dict) -> Callable[[np.ndarray], dict | None]:
    """qpos (T, N) → ``quality_metrics`` against ``keypoints`` in the human wrist frame, for a mapper with target
    vectors to score by (the vector mapper); None for any other."""
    if not isinstance(r, Retargeter):
        return lambda qpos: None
    p_wrist = r.to_wrist_keypoints(keypoints, **kwargs)[0]
    return lambda qpos: quality_metrics(r, p_wrist, qpos)


def benchmark(r: Mapper, keypoints: np.ndarray, kwargs: dict) -> dict:
    """Both paths over ``keypoints``; times from time.perf_counter, qualities in the human wrist frame."""
    quality = scorer(r, keypoints, kwargs)
    # One untimed solve per path first: the first call loads the compiled kernels, a cost later frames never pay.
    r.retarget(keypoints[0], **kwargs)
    r.retarget_batch(keypoints[:1], **kwargs)
    r.retarget_batch(keypoints[:2], sequence=True, **kwargs)
    stream, seconds = run_stream(r, keypoints, **kwargs)  # resets first, so the warm-up leaves no trace

    def timed(**extra) -> tuple[BatchResult, float]:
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
            "quality": quality(stream.qpos),
            "sim": _sim_check(r, stream.qpos),
        },
        "batch": {
            "frames_per_s": batch_fps,
            "runs": BATCH_RUNS,
            "mean_iterations": float(batch.iterations.mean()),
            "converged_share": float(batch.converged.mean()),
            "quality": quality(batch.qpos),
            "sim": _sim_check(r, batch.qpos),
        },
        "batch_sequence": {  # retarget_batch(sequence=True): the input as a recording, warm-started runs
            "frames_per_s": sequence_fps,
            "runs": BATCH_RUNS,
            "mean_iterations": float(sequence.iterations.mean()),
            "converged_share": float(sequence.converged.mean()),
            "quality": quality(sequence.qpos),
        },
    }


def _sim_check(r: Mapper, qpos: np.ndarray) -> dict:
    """The PyBullet check's totals (self-collision frames, limits, tracking) for one output trajectory."""
    from handretarget.sim.check import check_trajectory  # pybullet prints a banner on import: only when needed

    config = r.config
    summary = check_trajectory(
        config.urdf, r.joint_names, qpos, r.lower, r.upper, config.sim, held=config.held
    ).summary()
    summary.pop("colliding_pairs_max_depth_mm")
    return summary


MARKDOWN_ROWS = (
    "per frame p50 / p99", f"throughput (median of {BATCH_RUNS} calls)", "converged",
    "wrist→tip length error, mean / p95", "thumb→finger length error, mean / p95",
    "human pinch pairs (< 2 cm) kept < 2 cm", "jitter, mean \\|Δ²q\\|", "lag behind the human motion",
    "joint-limit violations", "self-collision frames (PyBullet check)", "tracking error at 30 fps, median / max",
)  # fmt: skip
MARKDOWN_HEADER = ("", "streaming (`retarget`, warm start)", "batch (`retarget_batch`, cold)",
                   "batch, `sequence=True` (warm-started runs)")  # fmt: skip


def _column(path: dict, frames: int) -> list[str]:
    """One path's figures in ``MARKDOWN_ROWS`` order; "—" where the path has no such figure."""
    q, sim = path["quality"], path.get("sim")
    none = "—"
    if q is None:
        quality = [none] * 6
    else:
        kept, pairs = q["pinch_preserved"]["share"], q["pinch_preserved"]["human_pinch_pairs"]
        wrist, thumb = q["wrist_tip_error_mm"], q["thumb_finger_error_mm"]
        quality = [
            f"{wrist['mean']:.1f} / {wrist['p95']:.1f} mm", f"{thumb['mean']:.1f} / {thumb['p95']:.1f} mm",
            none if kept is None else f"{round(kept * pairs)} / {pairs}", f"{q['jitter']:.4f} rad",
            f"{q['motion_lag_frames']:.2f} frames", str(q["limit_violations"]),
        ]  # fmt: skip
    if sim is None:
        check = [none, none]
    else:
        tracking = sim["tracking_error_rad"]
        check = [f"{sim['self_collision_frames']} / {sim['frames']}",
                 f"{tracking['median'] * 1e3:.2f} mrad / {tracking['max']:.2f} rad"]  # fmt: skip
    return [
        f"{path['p50_ms']:.3f} / {path['p99_ms']:.3f} ms" if "p50_ms" in path else none,
        f"{path['frames_per_s']:,.0f} frames/s" if "frames_per_s" in path else none,
        f"{round(path['converged_share'] * frames)} / {frames}",
        *quality,
        *check,
    ]


def format_markdown(report: dict, machine: Machine) -> str:
    """The report as one table, a column per path, under a line naming the config, input and machine."""
    inp = report["input"]
    columns = [_column(report[k], inp["frames"]) for k in ("stream", "batch", "batch_sequence")]
    caption = (f"`{report['config']}`, {inp['source']} ({inp['frames']} frames, {inp['frame']} frame); torch "
               f"{report['torch']}. {machine.line(report['torch_threads'])}")  # fmt: skip
    return f"{caption}\n\n{table(MARKDOWN_HEADER, list(zip(MARKDOWN_ROWS, *columns, strict=True)))}"


def run(args: argparse.Namespace) -> int:
    machine = Machine()
    torch.set_num_threads(args.threads)
    keypoints, frame, description = load_bench_input(args.input, args.frame)
    r = load_mapper(args.config)
    if not isinstance(r, Retargeter):
        print(f"handretarget bench: {r.config.name} is a {r.config.mapper} config; quality is scored against the "
              "vector mapper's target vectors, so every path's quality is null", file=sys.stderr)  # fmt: skip
    kwargs = keypoint_kwargs(args, frame)
    figures = benchmark(r, keypoints, kwargs)
    report = {
        "input": {"source": description, "frames": int(len(keypoints)), "frame": frame, "landmarks": args.landmarks},
        "config": r.config.name,
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        **figures,
    }
    print(format_markdown(report, machine) if args.markdown else json.dumps(report, indent=2))
    return 0
