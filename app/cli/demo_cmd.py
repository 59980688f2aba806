"""``handretarget demo``: stream the built-in input through a robot config's mapper and say how it went.

It is what ``make serve`` runs until the HTTP service exists: one command that shows the whole data path
working on a fresh machine, with or without shared/ beside the repository.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

from handretarget.cli.bench_cmd import DEFAULT_THREADS
from handretarget.cli.io import default_input, write_result
from handretarget.cli.options import add_config, positive_int
from handretarget.cli.runs import run_stream
from handretarget.quality import quality_metrics
from handretarget.retarget.mappers import load_mapper
from handretarget.retarget.vector import Retargeter

OUTPUT_NAME = "demo_qpos.npz"


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="stream the built-in input, print a summary, write the joints (.npz)")
    add_config(p)
    p.add_argument("--threads", type=positive_int, default=DEFAULT_THREADS, help="torch CPU threads (default: 2)")
    p.add_argument(
        "-o", "--output", type=Path, metavar="FILE.npz",
        help=f"where the joints go (default: {OUTPUT_NAME} in a new temporary directory, printed)",
    )  # fmt: skip
    p.set_defaults(run=run)


def _mm(stats: dict) -> str:
    return "n/a" if stats["mean"] is None else f"mean {stats['mean']:.1f} mm, p95 {stats['p95']:.1f} mm"


def _quality_rows(q: dict) -> list[tuple[str, str]]:
    pinch = q["pinch_preserved"]
    pinch_text = "no human pinch" if pinch["share"] is None else f"{pinch['share']:.1%}"
    jitter = "n/a" if q["jitter"] is None else f"{q['jitter']:.4f} rad"
    return [
        ("wrist→tip error", _mm(q["wrist_tip_error_mm"])),
        ("pinch preserved", f"{pinch_text} of {pinch['human_pinch_pairs']} human pinch pairs"),
        ("jitter", f"{jitter} (mean |Δ²q|)"),
        ("limit violations", f"{q['limit_violations']}"),
    ]


def run(args: argparse.Namespace) -> int:
    torch.set_num_threads(args.threads)
    inp = default_input()
    r = load_mapper(args.config)
    kwargs: dict[str, Any] = {"frame": inp.frame, "landmarks": "world", "image_size": None}
    stream, seconds = run_stream(r, inp.keypoints, **kwargs)
    if isinstance(r, Retargeter):
        quality = _quality_rows(quality_metrics(r, r.to_wrist_keypoints(inp.keypoints, **kwargs)[0], stream.qpos))
    else:
        quality = [("quality", f"n/a: scored against target vectors, which the {r.config.mapper} mapper has none of")]
    output = args.output or Path(tempfile.mkdtemp(prefix="handretarget-demo-")) / OUTPUT_NAME
    path = write_result(output, r.joint_names, stream)
    print(f"handretarget demo: {r.config.name}, {inp.description}, streamed with {torch.get_num_threads()} threads")
    for label, value in (
        ("frames", f"{len(stream.qpos)}"),
        ("per-frame p50", f"{np.percentile(seconds * 1e3, 50):.1f} ms"),
        ("converged", f"{stream.converged.mean():.1%}"),
        *quality,
        ("wrote", f"{path}"),
    ):
        print(f"  {label:<17} {value}")
    return 0
