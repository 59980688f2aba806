"""Running a retargeter over a whole sequence: batched in chunks, or streamed frame by frame."""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np
from tqdm import tqdm

from handretarget.retarget.base import BatchResult, RetargetResult

CHUNK = 256  # frames per batched solve: bounds memory, and gives the progress bar steps


class Batched(Protocol):
    """What ``run_batch`` uses of a mapper (any ``Mapper``, or a ``MapperBase`` such as ``Retargeter``)."""

    def retarget_batch(self, hand, **kwargs) -> BatchResult: ...


class Streamed(Protocol):
    """What ``run_stream`` uses of a mapper."""

    def reset(self) -> None: ...

    def retarget(self, hand, **kwargs) -> RetargetResult: ...


def run_batch(r: Batched, keypoints: np.ndarray, chunk: int | None = None, **kwargs) -> BatchResult:
    """(T, 21, 3) → BatchResult, independent cold solves in chunks of ``CHUNK``; a bar on stderr when T > chunk."""
    chunk = chunk or CHUNK  # read at call time, so tests can shrink it
    n_frames = keypoints.shape[0]
    parts = []
    with tqdm(total=n_frames, unit="frame", desc="retarget", disable=n_frames <= chunk) as bar:
        for start in range(0, n_frames, chunk):
            parts.append(r.retarget_batch(keypoints[start : start + chunk], **kwargs))
            bar.update(parts[-1].qpos.shape[0])
    fields = ("qpos", "cost", "iterations", "converged")
    return BatchResult(**{f: np.concatenate([getattr(b, f) for b in parts]) for f in fields})


def run_stream(r: Streamed, keypoints: np.ndarray, **kwargs) -> tuple[BatchResult, np.ndarray]:
    """(T, 21, 3) → (BatchResult, seconds per frame (T,)): reset, then warm-started frame after frame."""
    r.reset()
    results, seconds = [], np.empty(keypoints.shape[0])
    for t, p in enumerate(tqdm(keypoints, unit="frame", desc="stream")):
        start = time.perf_counter()
        results.append(r.retarget(p, **kwargs))
        seconds[t] = time.perf_counter() - start
    out = BatchResult(
        qpos=np.stack([res.qpos for res in results]).astype(np.float64),
        cost=np.array([res.cost for res in results]),
        iterations=np.array([res.iterations for res in results]),
        converged=np.array([res.converged for res in results]),
    )
    return out, seconds
