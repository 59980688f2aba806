"""How fast a command may move: per-joint velocity and acceleration limits, applied after the output filter.

A real hand follows its commands with motors of bounded speed: a command that jumps further than a joint
can move in one time step asks the motor for what it cannot do. ``CommandLimiter`` keeps each streamed
command within

- ``|q_k − q_{k−1}| ≤ v_max · dt`` (the URDF's ``<limit velocity>`` by default, the config's ``limits:``
  otherwise), and
- ``|v_k − v_{k−1}| ≤ a_max · dt``, braking ahead so that it stops at the target instead of overshooting it,
  and before a joint limit instead of hitting it (``_reach``: the speed from which braking at ``a_max``, one
  step of ``dt`` at a time, covers the distance left),

at the stream's own time step ``dt``: the client's timestamps when it sends them, else the times the frames
arrived. The velocity limit always holds; the acceleration limit holds at a steady step (where the step
changes from one frame to the next, a stop at a joint limit planned at one length may need more). A step
longer than ``max_step_s`` counts as ``max_step_s`` long, so after a gap the command moves on as it would at
that rate instead of jumping; a step of zero or less (a repeated or backwards timestamp), or under
``MIN_STEP_S``, or not finite, holds the command. The first command after a reset is the target itself: the limiter does
not know where the robot is then, and a stream starts from the hand it sees.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

DEFAULT_VELOCITY = math.pi  # rad/s, for a joint whose URDF states none (or 0): the Allegro's 3.14
RAMP_S = 0.05  # without a given acceleration: full speed is reached in this long (a = v / RAMP_S)
MIN_STEP_S = 1e-6  # a shorter time step moves nothing: the command holds

PerJoint = float | dict[str, float]


class LimitParams(BaseModel):
    """A config's ``limits:``. ``velocity`` and ``acceleration`` are one value for every joint or a mapping of
    joint names to values (the joints it leaves out keep the default)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    enabled: bool = Field(True, description="False: commands move as fast as the solver's answers (no limit).")
    velocity: PerJoint | None = Field(
        None, description=f"rad/s; default the URDF's <limit velocity> ({DEFAULT_VELOCITY:.2f} where it has none)."
    )
    acceleration: PerJoint | None = Field(
        None, description=f"rad/s²; default velocity / {RAMP_S} (full speed in {RAMP_S * 1e3:.0f} ms)."
    )
    max_step_s: float = Field(0.1, gt=0, description="A longer time step (a gap) counts as this long.")


def per_joint(value: PerJoint | None, names: list[str], default: np.ndarray, what: str) -> np.ndarray:
    """``value`` as an (N,) array in ``names`` order, ``default`` where it says nothing; ValueError naming a
    joint that is not one, or a value that is not positive and finite."""
    out = default.astype(np.float64).copy()
    given = {} if value is None else {n: value for n in names} if isinstance(value, (int, float)) else value
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ValueError(f"limits.{what}: {unknown} are not joints of this config (joint_names: {names})")
    for name, v in given.items():
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"limits.{what}: {name}: {v!r} is not a positive finite number")
        out[names.index(name)] = v
    return out


class CommandLimiter:
    """One stream's limiter state (the last command, its velocity and time); see the module docstring."""

    def __init__(self, v_max: np.ndarray, a_max: np.ndarray, lower: np.ndarray, upper: np.ndarray, *,
                 max_step_s: float = 0.1):  # fmt: skip
        self.v_max, self.a_max = np.asarray(v_max, np.float64), np.asarray(a_max, np.float64)
        self.lower, self.upper = np.asarray(lower, np.float64), np.asarray(upper, np.float64)
        self.max_step_s = max_step_s
        self.reset()

    def reset(self) -> None:
        self._q: np.ndarray | None = None
        self._v = np.zeros_like(self.v_max)
        self._t = 0.0

    def __call__(self, target: np.ndarray, t: float) -> np.ndarray:
        """The command toward ``target`` (N,) at time ``t`` (s): within the joint limits, and one limited step
        from the last command."""
        target = np.clip(np.asarray(target, np.float64), self.lower, self.upper)
        if self._q is None:
            self._q, self._v = target.copy(), np.zeros_like(self.v_max)
            self._t = t if math.isfinite(t) else -math.inf  # then the next finite time takes a max_step_s step
            return target.copy()
        if not math.isfinite(t):  # no time to measure a step by: hold, as for a backwards one
            return self._q.copy()
        dt = min(t - self._t, self.max_step_s)
        self._t = max(t, self._t)
        if not dt > MIN_STEP_S:  # a repeated, backwards or vanishing step holds (and no 0/0 below)
            return self._q.copy()
        _step(self._q, self._v, target, self.v_max, self.a_max, self.lower, self.upper, dt)  # in place
        return self._q.copy()


@nb.njit(cache=True, nogil=True)
def _reach(distance: float, a: float, dt: float) -> float:
    """The largest speed v from which steps of dt at v, v − h, v − 2h, … (h = a·dt) down to 0 cover at most
    ``distance``: the discrete form of √(2·a·d). With n = ⌊s⌋ for s(s + 1)/2 = d / (h·dt), the n + 1 steps
    before the stop cover (n + 1)·v·dt − h·dt·n(n + 1)/2 = d."""
    d, h = max(distance, 0.0), a * dt
    n = math.floor(math.sqrt(2.0 * d / (h * dt) + 0.25) - 0.5)
    return (d / dt + h * n * (n + 1) / 2) / (n + 1)


@nb.njit(cache=True, nogil=True)
def _step(q, v, target, v_max, a_max, lower, upper, dt):
    """One limited step of every joint, updating q and v in place: one compiled loop, since the same
    arithmetic in numpy calls was mostly call overhead on 16 joints (docs/benchmarks.md)."""
    for i in range(q.shape[0]):
        error = target[i] - q[i]
        down = min(v_max[i], _reach(q[i] - lower[i], a_max[i], dt))  # the speed toward each limit
        up = min(v_max[i], _reach(upper[i] - q[i], a_max[i], dt))
        to_target = _reach(abs(error), a_max[i], dt)
        vi = min(max(error / dt, -min(to_target, down)), min(to_target, up))
        vi = min(max(vi, v[i] - a_max[i] * dt), v[i] + a_max[i] * dt)
        vi = min(max(vi, -down), up)
        qi = min(max(q[i] + vi * dt, lower[i]), upper[i])
        v[i] = (qi - q[i]) / dt
        q[i] = qi


def steps_over(qpos: np.ndarray, t: np.ndarray, v_max: np.ndarray, *, max_step_s: float = 0.1,
               tol: float = 1e-9) -> np.ndarray:  # fmt: skip
    """(T, N) commands at times (T,) → (T−1,) bool: the steps where some joint moved faster than ``v_max``
    (the step's time capped at ``max_step_s``, as the limiter counts it)."""
    dt = np.minimum(np.diff(t), max_step_s)[:, None]
    return (np.abs(np.diff(qpos, axis=0)) > v_max * np.maximum(dt, 0.0) + tol).any(axis=1)


def limit_path(limiter: CommandLimiter, qpos: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(T, N) commands at times (T,) → the same path through ``limiter`` from a reset: what a stream would
    have commanded, for a batch or trajectory answer."""
    limiter.reset()
    return np.stack([limiter(q, float(tk)) for q, tk in zip(np.asarray(qpos, np.float64), t, strict=True)])
