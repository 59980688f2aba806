"""Feature statistics as LeRobot keeps them (``meta/stats.json``, and per episode in the episodes parquet):
min, max, mean, std (population) and count, per value of a vector feature; images per channel, in [0, 1].

NaN marks a value a frame lacks (human input of another kind) and is left out of its statistics.
"""

from __future__ import annotations

import warnings

import numpy as np


def vector_stats(values: np.ndarray) -> dict[str, list]:
    """values: (T, D) or (T,); statistics over T, each a list of D floats; count [T]."""
    x = np.asarray(values, dtype=np.float64).reshape(len(values), -1)
    with warnings.catch_warnings():  # a column of NaN only (a kind absent from an episode) has NaN statistics
        warnings.simplefilter("ignore", RuntimeWarning)
        stats = {"min": np.nanmin(x, axis=0), "max": np.nanmax(x, axis=0), "mean": np.nanmean(x, axis=0),
                 "std": np.nanstd(x, axis=0)}  # fmt: skip
    out = {k: [None if np.isnan(v) else float(v) for v in s] for k, s in stats.items()}
    out["count"] = [len(x)]
    return out


class ImageStats:
    """Per-channel running statistics of uint8 RGB images, scaled to [0, 1]; each (3, 1, 1) as LeRobot has."""

    def __init__(self) -> None:
        self.n_images = 0
        self._n = 0
        self._sum = np.zeros(3)
        self._sumsq = np.zeros(3)
        self._min = np.full(3, np.inf)
        self._max = np.full(3, -np.inf)

    def add(self, rgb: np.ndarray) -> None:
        x = rgb.reshape(-1, 3).astype(np.float64) / 255.0
        self.n_images += 1
        self._n += len(x)
        self._sum += x.sum(axis=0)
        self._sumsq += (x * x).sum(axis=0)
        self._min = np.minimum(self._min, x.min(axis=0))
        self._max = np.maximum(self._max, x.max(axis=0))

    def merge(self, other: ImageStats) -> None:
        self.n_images += other.n_images
        self._n += other._n
        self._sum += other._sum
        self._sumsq += other._sumsq
        self._min = np.minimum(self._min, other._min)
        self._max = np.maximum(self._max, other._max)

    def to_json(self) -> dict[str, list]:
        mean = self._sum / self._n
        std = np.sqrt(np.maximum(self._sumsq / self._n - mean * mean, 0.0))

        def per_channel(v: np.ndarray) -> list:
            return [[[float(c)]] for c in v]

        return {"min": per_channel(self._min), "max": per_channel(self._max), "mean": per_channel(mean),
                "std": per_channel(std), "count": [self.n_images]}  # fmt: skip
