"""Output filters for a streaming session (a vector config's default is a One-Euro filter,
``handretarget.retarget.vector_config.VECTOR_FILTER``; the other mappers' is none).

Both filters output a convex combination of in-limit joint vectors, so their output stays inside the joint
limits without a second clamp.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class FilterParams(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["none", "lowpass", "one_euro"] = "none"
    alpha: float = Field(0.5, gt=0, le=1, description="lowpass: weight of the new sample (1 = no filtering).")
    rate_hz: float = Field(30.0, gt=0, description="one_euro: sample rate assumed when no timestamp is given.")
    min_cutoff: float = Field(1.0, gt=0, description="one_euro: cutoff (Hz) at rest; lower = smoother.")
    beta: float = Field(0.3, ge=0, description="one_euro: cutoff growth with speed; higher = less lag.")
    d_cutoff: float = Field(1.0, gt=0, description="one_euro: cutoff (Hz) of the speed estimate.")


class JointFilter:
    """Per-session state of one filter; ``reset`` forgets the history."""

    def __init__(self, params: FilterParams):
        self.params = params
        self.reset()

    def reset(self) -> None:
        self._x: np.ndarray | None = None
        self._dx: np.ndarray | None = None
        self._t: float | None = None

    def __call__(self, q: np.ndarray, t: float | None = None) -> np.ndarray:
        p = self.params
        if p.kind == "none":
            return q
        if self._x is None:
            self._x, self._dx, self._t = q.copy(), np.zeros_like(q), t
            return q
        if p.kind == "lowpass":
            self._x = self._x + p.alpha * (q - self._x)
            return self._x.copy()
        dt = 1.0 / p.rate_hz
        if t is not None and self._t is not None and t > self._t:
            dt = t - self._t
        self._t = t
        dx = (q - self._x) / dt
        self._dx = self._dx + _alpha(p.d_cutoff, dt) * (dx - self._dx)
        cutoff = p.min_cutoff + p.beta * np.abs(self._dx)
        self._x = self._x + _alpha(cutoff, dt) * (q - self._x)
        return self._x.copy()


def _alpha(cutoff: float | np.ndarray, dt: float) -> float | np.ndarray:
    tau = 1.0 / (2.0 * math.pi * cutoff)
    return 1.0 / (1.0 + tau / dt)
