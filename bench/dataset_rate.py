"""Dataset benchmark (not part of ``make test``): ``handretarget dataset``'s frames/s on the local process pool
with 1 and 2 workers and on a local Ray cluster with 1 and 2 CPUs, side by side in one run on the same clips.

The clips are cut from the shared video (full 1280×720, 30 fps). Each executor first runs the clips once
("cold": its processes start and build their mappers; a Ray cluster's own start is not counted), then
``--repeats`` more times on its now-warm processes into fresh output folders ("warm", the median). The two
pools take turns run by run; the Ray clusters (one at a time) follow. Frames/s = every clip's frames over
the run's wall time.

    .venv/bin/python bench/dataset_rate.py [--clips 4] [--frames 60] [--repeats 3] [--no-ray]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import torch

from handretarget.dataset.executors import Executor, PoolExecutor, RayExecutor
from handretarget.dataset.run import run_dataset
from handretarget.dataset.tasks import make_tasks

VIDEO = Path(__file__).resolve().parents[1] / ".." / "shared" / "fixtures" / "human_hand_video.mp4"


def make_clips(directory: Path, n: int, frames: int) -> None:
    cap = cv2.VideoCapture(str(VIDEO))
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    for i in range(n):
        size = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        writer = cv2.VideoWriter(str(directory / f"clip{i}.mp4"), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
        for _ in range(frames):
            ok, bgr = cap.read()
            if not ok:
                sys.exit(f"{VIDEO}: too short for {n} clips of {frames} frames")
            writer.write(bgr)
        writer.release()
    cap.release()


class Borrowed(Executor):
    """The executor for one ``run_dataset`` call, left open when the call ends, so the next run finds its
    processes warm."""

    def __init__(self, executor: Executor):
        self.inner, self.workers = executor, executor.workers

    def run(self, tasks):
        return self.inner.run(tasks)


def one_run(label: str, executor: Executor, clips: Path, out: Path) -> float:
    """Frames/s of one run of every clip into the new folder ``out``."""
    tasks = make_tasks(clips, out, "npz", "allegro_right")
    start = time.perf_counter()
    run = run_dataset(tasks, out, lambda: Borrowed(executor), progress=False)
    wall = time.perf_counter() - start
    if run.failed:
        sys.exit(f"{label}: {run.failed}")
    return sum(v["frames"] for v in run.videos) / wall


def measure(executors: dict[str, Executor], clips: Path, work: Path, repeats: int) -> list[dict]:
    """Each executor's cold run, then its warm runs, taking turns so a change in the machine's load falls on
    every executor alike."""
    rates: dict[str, list[float]] = {label: [] for label in executors}
    try:
        for r in range(repeats + 1):
            for label, executor in executors.items():
                rates[label].append(one_run(label, executor, clips, work / f"{label.replace(' ', '_')}-{r}"))
    finally:
        for executor in executors.values():
            executor.close()
    return [{"label": label, "cold": x[0], "warm": statistics.median(x[1:]), "warm_all": x[1:]}
            for label, x in rates.items()]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clips", type=int, default=4)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-ray", action="store_true")
    args = parser.parse_args()
    if not VIDEO.is_file():
        sys.exit(f"shared video absent: {VIDEO}")
    torch.set_num_threads(1)
    load_before = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    with tempfile.TemporaryDirectory() as tmp:
        clips, work = Path(tmp) / "clips", Path(tmp) / "out"
        clips.mkdir()
        make_clips(clips, args.clips, args.frames)
        pools = {f"pool {n} worker{'s' * (n > 1)}": PoolExecutor(n) for n in (1, 2)}
        results = measure(pools, clips, work, args.repeats)
        if not args.no_ray:
            for n in (1, 2):  # one Ray cluster at a time; "local": a new one of n CPUs, never one already running
                ray = {f"ray {n} CPU{'s' * (n > 1)}": RayExecutor("local", num_cpus=n)}
                results += measure(ray, clips, work, args.repeats)
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"{args.clips} clips × {args.frames} frames (1280×720), {os.cpu_count()} CPUs, "
          f"median of {args.repeats} warm runs; load average {load_before} before, {load} after")  # fmt: skip
    print(f"{'executor':<16} {'cold frames/s':>14} {'warm frames/s':>14}  warm runs")
    for r in results:
        runs = ", ".join(f"{x:.1f}" for x in r["warm_all"])
        print(f"{r['label']:<16} {r['cold']:>14.1f} {r['warm']:>14.1f}  {runs}")


if __name__ == "__main__":
    main()
