"""``handretarget dataset VIDEOS_DIR|LIST -o OUT``: every video detected and retargeted, one task per video, on
a local process pool (``--workers``) or a Ray cluster (``--ray``); resumable (``handretarget.dataset``).

Exit codes: 0 every video done (now or before), 2 a bad input or any video that finally failed (listed).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from handretarget.cli.options import add_config, add_video_options, positive_int
from handretarget.dataset.executors import PoolExecutor, RayExecutor
from handretarget.dataset.run import run_dataset
from handretarget.dataset.summary import json_summary, table
from handretarget.dataset.tasks import FORMATS, make_tasks
from handretarget.errors import InvalidInput
from handretarget.retarget.mappers import load_mapper_config

EXIT_FAILED = 2


def add_parser(sub) -> None:
    p = sub.add_parser(
        "dataset",
        help="detect and retarget every video of a directory or list, on a process pool or a Ray cluster",
        description="One task per video; each output is written whole under OUT (npz: OUT/<name>.npz, the arrays "
        "`handretarget video` writes; lerobot: OUT/recordings/<name>/ per video and OUT/lerobot/, one LeRobot v3.0 "
        "dataset with one episode per video). Videos already done are skipped; a failed one is retried. A table "
        "goes to stderr, one JSON summary line to stdout.",
    )
    p.add_argument("input", metavar="VIDEOS_DIR|LIST",
                   help="a directory of videos (.mp4 .avi .mov .mkv) or a file with one path a line")  # fmt: skip
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the output directory (made if absent)")
    add_config(p)
    p.add_argument("--format", default="npz", choices=FORMATS, help="npz per video (default) or a LeRobot dataset")
    p.add_argument("--workers", type=positive_int, metavar="N", help="local processes (default: the CPUs)")
    p.add_argument("--ray", metavar="ADDRESS|auto",
                   help="run on a Ray cluster: its address, or auto (a running one, else a new local one)")  # fmt: skip
    p.add_argument("--retries", type=int, default=1, metavar="N", help="retries of a failed video (default 1)")
    add_video_options(p, "the videos")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.retries < 0:
        raise InvalidInput(f"--retries: must be 0 or more, got {args.retries}")
    if args.ray is not None and args.workers is not None:
        raise InvalidInput("--workers is for the local pool; a Ray cluster runs as many as it has CPUs")
    load_mapper_config(args.config)  # a wrong config fails here, once, not in every worker
    out = Path(args.output).expanduser().absolute()
    tasks = make_tasks(args.input, out, args.format, args.config, mirrored=args.mirrored,
                       detector_model=args.detector_model, max_frames=args.max_frames)  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)

    def executor():
        return RayExecutor(args.ray) if args.ray is not None else PoolExecutor(args.workers)

    start = time.perf_counter()
    result = run_dataset(tasks, out, executor, retries=args.retries, progress=not args.no_progress)
    wall_s = time.perf_counter() - start
    print(table(result, wall_s), file=sys.stderr)
    skipped = sum(v["status"] == "skipped" for v in result.videos)
    if skipped:
        print(f"handretarget: {skipped} video(s) already done in {out}, skipped", file=sys.stderr)
    if result.dataset is not None:
        print(f"handretarget: LeRobot dataset of {result.dataset['episodes']} episode(s), "
              f"{result.dataset['frames']} frames, in {result.dataset['output']}", file=sys.stderr)  # fmt: skip
    for v in result.failed:
        print(f"handretarget: failed after {v['attempts']} attempt(s): {v['video']}: {v['error']}", file=sys.stderr)
    context = {"format": args.format, "output": str(out), "executor": "ray" if args.ray else "pool"}
    print(json.dumps(json_summary(result, wall_s, **context)))
    return EXIT_FAILED if result.failed else 0
