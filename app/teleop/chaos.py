"""Chaotic pseudo-random numbers: the logistic map x_{n+1} = 4 x_n (1 − x_n), shuffled by an LCG.

Why a table: each map value is a parabola of the previous one, so consecutive values are strongly dependent.
Holding L of them and letting a linear congruential generator pick which one to hand out (then refilling that
slot with the next map value) breaks up that short-range structure, in the manner of the Bays–Durham shuffle.

Distribution: at r = 4 the map's invariant density is the arcsine law on (0, 1), p(x) = 1/(π√(x(1−x))), so
the output is arcsine-distributed, piled up near 0 and 1, not uniform. u = (2/π)·arcsin(√x) is exactly uniform
for that law (``to_uniform``).

Floating point: the real map is chaotic, but doubles are a finite set, and an orbit can land on a fixed point
(0, or 0.75, which maps to itself exactly) or on a value that rounds to 1 (0.5 → 1 → 0 → 0 …) and stay there.
Every new value is checked (outside (0, 1), equal to 0.75, or equal to the value one or two steps before) and,
when the orbit has collapsed, the map restarts from a fresh LCG draw; ``reseeds`` counts the restarts. Longer
floating-point cycles are not detected.

Everything is integer arithmetic or IEEE double operations in a fixed order, so a seed gives the same sequence
in every process on the same platform.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np

from handretarget.errors import InvalidInput

# Numerical Recipes' 32-bit "quick and dirty" generator (Press et al., 2nd ed., §7.1). Full period 2^32 by the
# Hull–Dobell theorem: c is odd and a − 1 is a multiple of 4.
LCG_A = 1664525
LCG_C = 1013904223
LCG_M = 2**32

# Starts that collapse in one or two steps: 0.25 → 0.75 → 0.75 …, 0.5 → 1 → 0 → 0 …
_COLLAPSING_STARTS = (0.25, 0.5, 0.75)


def mix32(seed: int) -> int:
    """MurmurHash3's 32-bit finaliser, a bijection: neighbouring seeds start the LCG far apart.

    Without it seeds 0 and 1 would give first draws only a/2^32 ≈ 4e-4 apart, hence map start values that
    agree for the first dozen steps.
    """
    h = seed % LCG_M
    h ^= h >> 16
    h = (h * 0x85EBCA6B) % LCG_M
    h ^= h >> 13
    h = (h * 0xC2B2AE35) % LCG_M
    h ^= h >> 16
    return h


class Lcg:
    """s_{n+1} = (a·s_n + c) mod m. Only the high bits are used: bit b of a power-of-two LCG has period 2^(b+1)."""

    def __init__(self, state: int) -> None:
        self._state = state % LCG_M

    def next_u32(self) -> int:
        self._state = (LCG_A * self._state + LCG_C) % LCG_M
        return self._state

    def index(self, n: int) -> int:
        """An index in [0, n) from the top bits of one draw."""
        return (self.next_u32() * n) >> 32

    def uniform(self) -> float:
        """A double strictly inside (0, 1) with 52 random bits (the top 26 of two draws)."""
        k = ((self.next_u32() >> 6) << 26) | (self.next_u32() >> 6)
        return (k + 0.5) / 2.0**52


@overload
def to_uniform(x: float) -> float: ...
@overload
def to_uniform(x: np.ndarray) -> np.ndarray: ...
def to_uniform(x: float | np.ndarray) -> float | np.ndarray:
    """u = (2/π)·arcsin(√x): the arcsine law's CDF, so an arcsine-distributed x gives an exactly uniform u."""
    return (2.0 / np.pi) * np.arcsin(np.sqrt(x))


class LogisticTable:
    """The shuffled logistic-map generator: a table of ``size`` map values, an LCG picks which to output.

    seed: 0 ≤ seed < 2^32; it sets the LCG state (through ``mix32``) and the map's start value (the first
    arcsine draw from the LCG). x0: force the map's start value in [0, 1], for tests of the collapse handling.
    """

    def __init__(self, seed: int, size: int = 64, *, x0: float | None = None) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < LCG_M:
            raise InvalidInput(f"seed: must be an integer in [0, 2^32), got {seed!r}")
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise InvalidInput(f"table_size: must be an integer >= 1, got {size!r}")
        if x0 is not None and not (isinstance(x0, (int, float)) and 0.0 <= x0 <= 1.0):
            raise InvalidInput(f"x0: must be a number in [0, 1], got {x0!r}")
        self._lcg = Lcg(mix32(seed))
        self._reseeds = 0
        self._x_prev = math.nan
        self._x = self._fresh() if x0 is None else float(x0)
        self._table = [self._step() for _ in range(size)]

    @property
    def reseeds(self) -> int:
        """How many times the map collapsed and was restarted from the LCG."""
        return self._reseeds

    @property
    def table(self) -> tuple[float, ...]:
        return tuple(self._table)

    def next(self) -> float:
        """One arcsine-distributed value in (0, 1): t_j for an LCG-chosen j, then t_j ← the next map value."""
        j = self._lcg.index(len(self._table))
        out = self._table[j]
        self._table[j] = self._step()
        return out

    def draw(self, n: int) -> np.ndarray:
        """(n,) float: the next n values of ``next``."""
        return np.array([self.next() for _ in range(n)], dtype=float)

    def _step(self) -> float:
        x_new = 4.0 * self._x * (1.0 - self._x)
        # `not 0 < x < 1` also catches NaN.
        if not 0.0 < x_new < 1.0 or x_new == 0.75 or x_new == self._x or x_new == self._x_prev:
            self._reseeds += 1
            x_new = self._fresh()
        self._x_prev, self._x = self._x, x_new
        return x_new

    def _fresh(self) -> float:
        """An arcsine draw x = sin²(πu/2) from the LCG, so a restart does not bend the output distribution."""
        while True:
            x = math.sin(0.5 * math.pi * self._lcg.uniform()) ** 2
            if 0.0 < x < 1.0 and x not in _COLLAPSING_STARTS:
                return x
