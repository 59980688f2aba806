"""A dataset run: skip the videos already done, process the rest on an executor, retry the failures, and
(``--format lerobot``) export what is done as one dataset.

Resuming is by output: a video whose finished output exists is skipped, whatever run made it; a partial
output a killed worker left is removed first and its video done again. A video that fails is retried, in a
later round, up to ``retries`` more times; one that still fails is reported and the others carry on.
"""

from __future__ import annotations

import json
import logging
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from handretarget.dataset.executors import Executor
from handretarget.dataset.lerobot import export_dataset
from handretarget.dataset.tasks import VideoTask, leftover_partials
from handretarget.dataset.worker import SUMMARY_NAME, result

log = logging.getLogger(__name__)


@dataclass
class DatasetRun:
    videos: list[dict]  # one summary per task, in the tasks' order, each with ``attempts`` (0: skipped)
    dataset: dict | None = None  # lerobot format: the export's summary, when one was written
    removed: list[str] = field(default_factory=list)  # partial outputs of an earlier run, removed

    @property
    def failed(self) -> list[dict]:
        return [v for v in self.videos if v["status"] == "failed"]


def done_summary(task: VideoTask) -> dict:
    """A finished output's counts, read back from it (frames/s is not known: nothing ran)."""
    counts = (0, 0, 0)  # frames, detected, retargeted
    try:
        if task.fmt == "npz":
            with np.load(task.output, allow_pickle=False) as data:
                detected, retargeted = data["detected"], data["retargeted"]
            counts = (len(detected), int(detected.sum()), int(retargeted.sum()))
        else:
            body = json.loads((Path(task.output) / SUMMARY_NAME).read_text())
            counts = (int(body["frames"]), int(body["detected"]), int(body["retargeted"]))
    except (OSError, ValueError, KeyError) as exc:
        log.warning("%s: done, but its counts cannot be read back (%s)", task.output, exc)
    frames, detected_n, retargeted_n = counts
    done = result(task, "skipped", frames=frames, detected=detected_n, retargeted=retargeted_n)
    return done | {"seconds": None, "pid": None}


def run_dataset(tasks: list[VideoTask], out: Path, make_executor: Callable[[], Executor], *, retries: int = 1,
                progress: bool = True) -> DatasetRun:  # fmt: skip
    """Process every task (``make_tasks(..., out, ...)``) not yet done; the executor is made only when there is
    work for it."""
    removed = leftover_partials(out)
    for p in removed:
        log.warning("%s: a partial output an interrupted run left; removed", p)
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
    outcome: dict[str, dict] = {t.name: done_summary(t) | {"attempts": 0} for t in tasks if t.done}
    pending = [t for t in tasks if t.name not in outcome]
    attempts = dict.fromkeys((t.name for t in pending), 0)
    if pending:
        with make_executor() as executor, tqdm(total=len(pending), unit="video", desc="dataset",
                                               disable=not progress) as bar:  # fmt: skip
            for round_ in range(retries + 1):
                by_name = {t.name: t for t in pending}
                failed = []
                for summary in executor.run(pending):
                    name = summary["name"]
                    attempts[name] += 1
                    outcome[name] = summary | {"attempts": attempts[name]}
                    if summary["status"] == "failed":
                        failed.append(by_name[name])
                        if round_ < retries:
                            log.warning("%s: failed (%s); will retry", summary["video"], summary["error"])
                            bar.total += 1
                    bar.update(1)
                    bar.set_postfix(failed=sum(o["status"] == "failed" for o in outcome.values()), refresh=False)
                pending = failed
                if not pending:
                    break
    run = DatasetRun([outcome[t.name] for t in tasks], removed=[str(p) for p in removed])
    if tasks and tasks[0].fmt == "lerobot":
        finished_now = any(v["status"] == "done" for v in run.videos)
        run.dataset = export_dataset(tasks, out, rebuild=finished_now)
    return run
