"""Running a retargeter over a whole sequence: batched in chunks, or streamed frame by frame."""

from __future__ import annotations

import time

import numpy as np
from tqdm import tqdm

from handretarget.cli.io import Readings
from handretarget.human.devices import DeviceOptions, open_device
from handretarget.result import BatchResult
from handretarget.retarget.base import Mapper
from handretarget.stream import Stream

CHUNK = 256  # frames per batched solve: bounds memory, and gives the progress bar steps


def run_batch(r: Mapper, keypoints: np.ndarray, chunk: int | None = None, **kwargs) -> BatchResult:
    """(T, 21, 3) → BatchResult, independent cold solves in chunks of ``CHUNK``; a bar on stderr when T > chunk."""
    chunk = chunk or CHUNK  # read at call time, so tests can shrink it
    n_frames = keypoints.shape[0]
    parts = []
    with tqdm(total=n_frames, unit="frame", desc="retarget", disable=n_frames <= chunk) as bar:
        for start in range(0, n_frames, chunk):
            parts.append(r.retarget_batch(keypoints[start : start + chunk], **kwargs))
            bar.update(parts[-1].qpos.shape[0])
    return BatchResult.concat(parts)


def run_stream(r: Mapper, keypoints: np.ndarray, *, t: np.ndarray | None = None,
               **kwargs) -> tuple[BatchResult, np.ndarray]:  # fmt: skip
    """(T, 21, 3) → (BatchResult, seconds per frame (T,)): a new stream, warm-started frame after frame; ``t``
    (T,) the frames' times (s), else they are the filter's rate apart."""
    stream, name = Stream.of(r), r.config.name
    results, seconds = [], np.empty(keypoints.shape[0])
    for k, p in enumerate(tqdm(keypoints, unit="frame", desc="stream")):
        start = time.perf_counter()
        results.append(stream.solve(name, p, t=None if t is None else float(t[k]), **kwargs))
        seconds[k] = time.perf_counter() - start
    return BatchResult.stack(results), seconds


def run_readings(r: Mapper, readings: Readings, options: DeviceOptions | None = None) -> BatchResult:
    """An input device's readings, streamed in order on a new stream → BatchResult."""
    device, stream, name = open_device(readings.device, r.config.hand, options), Stream.of(r), r.config.name
    results = [stream.solve_reading(name, device.read(fields), t=t, seq=k)
               for k, (fields, t) in enumerate(zip(tqdm(readings.readings, unit="reading", desc="stream"),
                                                   readings.t, strict=True))]  # fmt: skip
    return BatchResult.stack(results)
