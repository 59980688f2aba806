"""The delayed link of a space-teleoperation simulator: T = T_m + T_i, and a FIFO that applies it.

T_m is the constant light-time and relay delay. T_i is the jitter: a base variable y in (0, 1) from the
shuffled logistic map (``chaos.py``), arcsine-distributed or transformed to uniform, scaled as

    T_i = min + (max − min)·y^k,

so T_i always lies in [min, max]. k > 0 is solved once so that E[T_i] is the requested mean:
E[y^k] = (mean − min)/(max − min), with E[y^k] = 1/(k + 1) for uniform y and Γ(k + ½)/(√π·Γ(k + 1)) =
B(k + ½, ½)/π for arcsine y. A power keeps the range exact, which a shifted or clipped distribution would not.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, Literal, Protocol, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from scipy.optimize import brentq
from scipy.special import betaln

from handretarget.errors import InvalidInput
from handretarget.teleop.chaos import LCG_M, LogisticTable, to_uniform

Distribution = Literal["arcsine", "uniform"]

# log E[y^k] for each base distribution; both fall strictly from 0 (k → 0) towards −∞.
_LOG_MOMENT: dict[str, Callable[[float], float]] = {
    "uniform": lambda k: -math.log1p(k),
    "arcsine": lambda k: float(betaln(k + 0.5, 0.5)) - math.log(math.pi),
}
_K_BRACKET = (1e-12, 1e12)  # beyond it the mean sits within ~1e-12 of an end of the range


class DelayParams(BaseModel):
    """Seconds throughout. ``DelayParams(...)`` with a bad value raises ``InvalidInput`` naming the field
    (``model_validate`` wraps the same message in pydantic's ``ValidationError``, also a ``ValueError``)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    constant_s: float = Field(3.0, ge=0, description="T_m: the fixed part of the delay (light time and relays).")
    jitter_min_s: float = Field(0.0, ge=0, description="Smallest jitter T_i.")
    jitter_max_s: float = Field(0.5, ge=0, description="Largest jitter T_i.")
    jitter_mean_s: float = Field(
        0.2, ge=0, description="E[T_i]: strictly between min and max, or equal to both for a jitter-free link."
    )
    table_size: int = Field(64, ge=1, description="L: map values held for the LCG to pick from.")
    seed: int = Field(0, ge=0, lt=LCG_M, description="Sets both the LCG state and the map's start value.")
    distribution: Distribution = Field(
        "arcsine", description="Law of the base variable y: the map's own arcsine law, or uniform via (2/π)·arcsin(√x)."
    )

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise InvalidInput(_summarise(exc)) from None

    @model_validator(mode="after")
    def _jitter_range(self) -> DelayParams:
        lo, hi, mean = self.jitter_min_s, self.jitter_max_s, self.jitter_mean_s
        if lo > hi:
            raise ValueError(f"jitter_min_s ({lo}) must not exceed jitter_max_s ({hi})")
        if lo == hi == mean:
            return self
        if not lo < mean < hi:
            raise ValueError(
                f"jitter_mean_s ({mean}) must lie strictly between jitter_min_s ({lo}) and jitter_max_s ({hi}), "
                "or equal both for a jitter-free link"
            )
        solve_exponent(self)  # raises for a mean too close to an end
        return self


def _summarise(exc: ValidationError) -> str:
    parts = []
    for err in exc.errors():
        field = ".".join(str(p) for p in err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        parts.append(f"{field}: {msg} (got {err['input']!r})" if field else msg)
    return "DelayParams: " + "; ".join(parts)


def solve_exponent(params: DelayParams) -> float:
    """k > 0 with E[min + (max − min)·y^k] = mean; 1.0 for a jitter-free link, where k does not matter."""
    lo, hi = params.jitter_min_s, params.jitter_max_s
    if lo == hi:
        return 1.0
    log_m = math.log((params.jitter_mean_s - lo) / (hi - lo))
    log_moment = _LOG_MOMENT[params.distribution]
    a, b = _K_BRACKET
    if not log_moment(b) < log_m < log_moment(a):
        raise ValueError(f"jitter_mean_s ({params.jitter_mean_s}) is too close to jitter_min_s or jitter_max_s")
    # Solve in log k: the root spans many decades, and brentq's tolerance is then relative.
    t = brentq(lambda t: log_moment(math.exp(t)) - log_m, math.log(a), math.log(b), xtol=1e-14, rtol=1e-15)
    return math.exp(t)


class DelaySource(Protocol):
    def next(self) -> float: ...


class DelayGenerator:
    """Draws link delays T = T_m + T_i (seconds); the same params, seed included, give the same sequence.

    map_start: force the logistic map's start value (tests of the collapse handling); None derives it from
    the seed.
    """

    def __init__(self, params: DelayParams | None = None, *, map_start: float | None = None) -> None:
        self.params = params if params is not None else DelayParams()
        self.exponent = solve_exponent(self.params)
        self._source = LogisticTable(self.params.seed, self.params.table_size, x0=map_start)

    @property
    def reseeds(self) -> int:
        """How often the logistic map collapsed (fixed point or short cycle) and was restarted."""
        return self._source.reseeds

    def next(self) -> float:
        """One total delay T = T_m + T_i in seconds."""
        return self.params.constant_s + float(self.jitter(1)[0])

    def jitter(self, n: int) -> np.ndarray:
        """(n,) float, seconds in [jitter_min_s, jitter_max_s]: the next n values of T_i (without T_m)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise InvalidInput(f"n: must be an integer >= 0, got {n!r}")
        y = self._source.draw(int(n))
        if self.params.distribution == "uniform":
            y = to_uniform(y)
        lo, hi = self.params.jitter_min_s, self.params.jitter_max_s
        return np.clip(lo + (hi - lo) * y**self.exponent, lo, hi)  # clip: only against rounding at hi


P = TypeVar("P")


@dataclass(frozen=True)
class Delivered(Generic[P]):
    """A packet and its times (s): t_due = t_send + drawn delay; t_release ≥ t_due is when it leaves the FIFO."""

    packet: P
    t_send: float
    t_due: float
    t_release: float

    @property
    def delay_s(self) -> float:
        """t_release − t_send: the delay the receiver sees, at least the drawn one."""
        return self.t_release - self.t_send


class DelayLine(Generic[P]):
    """A one-way FIFO link: each packet is delayed by a draw from ``delays`` and never overtakes another.

    Reordering rule: packets leave in the order they were sent. A packet is released at
    max(its own due time t_send + delay, the previous packet's release time), so jitter never reorders
    packets; a fast packet is held behind a slow one, as on a single serial link.

    delays: any object with ``next() -> float`` (seconds, finite, >= 0), usually a ``DelayGenerator``.
    ``reset`` empties the link but does not rewind ``delays``.
    """

    def __init__(self, delays: DelaySource) -> None:
        self._delays = delays
        self._queue: deque[Delivered[P]] = deque()
        self._last_send = -math.inf
        self._last_release = -math.inf

    @property
    def pending(self) -> int:
        """Packets sent and not yet returned by ``receive``."""
        return len(self._queue)

    def send(self, packet: P, t_send: float) -> Delivered[P]:
        """Queue ``packet`` sent at ``t_send`` (s, not before the previous send); returns its schedule."""
        t_send = _finite("t_send", t_send)
        if t_send < self._last_send:
            raise InvalidInput(f"t_send: {t_send} goes back before the previous send at {self._last_send}")
        delay = _finite("delay", self._delays.next())
        if delay < 0:
            raise InvalidInput(f"delay: the delay source returned a negative delay ({delay} s)")
        t_due = t_send + delay
        item = Delivered(packet, t_send, t_due, max(t_due, self._last_release))
        self._queue.append(item)
        self._last_send, self._last_release = t_send, item.t_release
        return item

    def receive(self, now: float) -> list[Delivered[P]]:
        """Every packet whose release time is <= ``now`` (s), oldest first; each is returned once."""
        now = _finite("now", now)
        out = []
        while self._queue and self._queue[0].t_release <= now:
            out.append(self._queue.popleft())
        return out

    def reset(self) -> None:
        """Drop every pending packet and forget the last send and release times."""
        self._queue.clear()
        self._last_send = -math.inf
        self._last_release = -math.inf


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(f"{name}: must be a number of seconds, got {value!r}") from None
    if not math.isfinite(v):
        raise InvalidInput(f"{name}: must be finite, got {v}")
    return v
