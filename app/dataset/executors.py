"""Where ``process_video`` runs: a local process pool or a Ray cluster, behind one interface.

``run(tasks)`` yields one summary per task as each finishes, in any order. A task whose process died or
whose remote call failed yields a ``failed`` summary like any other failure, so the caller handles one kind
of outcome. Only the task (paths, the config) goes out and only the summary comes back.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from handretarget.dataset.tasks import VideoTask
from handretarget.dataset.worker import prepare_process, process_video, result
from handretarget.errors import InvalidInput
from handretarget.extras import missing_extra

log = logging.getLogger(__name__)

Worker = Callable[[VideoTask], dict]


class Executor(ABC):
    workers: int  # how many videos run at once

    @abstractmethod
    def run(self, tasks: list[VideoTask]) -> Iterator[dict]: ...

    def close(self) -> None:  # noqa: B027 - most executors have nothing to let go of
        pass

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class PoolExecutor(Executor):
    """``workers`` local processes, kept for every round so each builds its mapper once. Started by a fork
    server that has imported the worker module: a fresh process per worker, not a fork of the caller."""

    def __init__(self, workers: int | None = None, fn: Worker = process_video):
        self.workers = workers or os.cpu_count() or 1
        self._fn = fn
        self._pool: ProcessPoolExecutor | None = None

    def _live_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(["handretarget.dataset.worker"])
            self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=prepare_process)
        return self._pool

    def run(self, tasks: list[VideoTask]) -> Iterator[dict]:
        pool = self._live_pool()
        futures = {pool.submit(self._fn, task): task for task in tasks}
        while futures:
            finished, _ = wait(futures, return_when=FIRST_COMPLETED)
            for future in finished:
                task = futures.pop(future)
                try:
                    yield future.result()
                except BrokenProcessPool:  # a worker died (killed, out of memory): every unfinished task fails
                    self._drop_pool()
                    yield result(task, "failed", error="a worker process died while this video was running")
                except Exception as exc:  # a summary that could not come back
                    yield result(task, "failed", error=f"{type(exc).__name__}: {exc}")

    def _drop_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None:  # interrupted: queued videos are not started (running ones end with Ctrl-C)
            self._drop_pool()
        self.close()


class RayExecutor(Executor):
    """One Ray task (1 CPU) per video. ``address``: a cluster's address, or ``auto``: the running cluster
    Ray finds (``RAY_ADDRESS``, or the one last started on this machine), else a new local one. ``num_cpus``
    caps a local cluster this starts. A cluster this starts is shut down on ``close``."""

    def __init__(self, address: str = "auto", num_cpus: int | None = None, fn: Worker = process_video):
        try:
            import ray
        except ImportError as exc:
            raise missing_extra("ray", exc) from exc
        self._ray = ray
        self._owned = not ray.is_initialized()
        if self._owned:
            kwargs: dict[str, Any] = {"num_cpus": num_cpus} if num_cpus else {}
            try:
                ray.init(address=None if address == "auto" else address, include_dashboard=False,
                         logging_level=logging.WARNING, **kwargs)  # fmt: skip
            except (ConnectionError, ValueError, RuntimeError) as exc:
                raise InvalidInput(f"--ray {address}: cannot connect ({exc})") from exc
        self.workers = int(ray.cluster_resources().get("CPU", 1))
        self._remote = ray.remote(num_cpus=1, max_retries=0)(fn)  # retries are the caller's, counted

    def run(self, tasks: list[VideoTask]) -> Iterator[dict]:
        ray = self._ray
        refs = {self._remote.remote(task): task for task in tasks}
        while refs:
            finished, _ = ray.wait(list(refs), num_returns=1)
            for ref in finished:
                task = refs.pop(ref)
                try:
                    yield ray.get(ref)
                except ray.exceptions.RayError as exc:  # the worker died, or the call itself failed
                    yield result(task, "failed", error=f"{type(exc).__name__}: {str(exc).splitlines()[0]}")

    def close(self) -> None:
        if self._owned and self._ray.is_initialized():
            self._ray.shutdown()
