"""What every mapper is: the ``Mapper`` protocol the service, CLI and experiments use, the result types, and
the one streaming ``Session``.

A mapper turns a ``HandState`` into robot joint commands. ``MapperBase`` does what every mapper shares —
reading the input into a HandState (and refusing one that lacks a part the mapper needs), the default
session, batches of streamed frames — so a new mapper supplies only its config, its limits and two solve
steps: ``step`` (one streamed frame, from what the previous frame left) and ``solve_batch`` (T frames at once).
"""

from __future__ import annotations

import functools
import os
from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal, Protocol

import numpy as np

from handretarget.config import MapperConfig, load_config
from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.derive import complete
from handretarget.human.state import HandState, Part
from handretarget.human.wrist_frame import read_hand_state
from handretarget.result import BatchResult, RetargetResult
from handretarget.retarget.filters import FilterParams, JointFilter
from handretarget.retarget.limiter import DEFAULT_VELOCITY, RAMP_S, CommandLimiter, per_joint
from handretarget.robot.urdf import read_urdf_velocities

Frame = Literal["world", "wrist"]
Landmarks = Literal["world", "image"]


class Mapper(Protocol):
    """What callers may use of any mapper. What only some offer, each says through a protocol of
    ``handretarget.retarget.capabilities`` (its config through ``handretarget.sim.capabilities``)."""

    lower: np.ndarray  # (N,) rad, joint_names order
    upper: np.ndarray  # (N,)

    @property
    def config(self) -> MapperConfig:
        """The mapper's own typed config (a subclass of MapperConfig)."""
        ...

    @property
    def needs(self) -> frozenset[Part]: ...

    @property
    def joint_names(self) -> list[str]: ...

    @property
    def velocity_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(velocity (N,) rad/s, acceleration (N,) rad/s²) a streamed command keeps within."""
        ...

    def limiter(self) -> CommandLimiter | None: ...

    def new_session(self, filter: FilterParams | None = None, *, warm_start: bool = True) -> Session: ...

    def retarget(self, hand, **kwargs) -> RetargetResult: ...

    def retarget_batch(self, hand, **kwargs) -> BatchResult: ...

    def reset(self) -> None: ...


class Session:
    """A mapper's streaming state: its warm start (whatever its ``step`` carries; with ``warm_start`` False each
    frame starts afresh), the output filter (the config's, or ``filter``) and the command limiter after it
    (``handretarget.retarget.limiter``; the config's ``limits``). ``reset`` forgets all three."""

    def __init__(self, mapper: MapperBase, filter: FilterParams | None = None, *, warm_start: bool = True):
        self._mapper, self._warm_start = mapper, warm_start
        self._filter = JointFilter(mapper.config.filter if filter is None else filter)
        self._limiter = mapper.limiter()
        self._step_s = 1.0 / self._filter.params.rate_hz  # a frame's time when none is given
        self.reset()

    def reset(self) -> None:
        self._previous: Any = None
        self._filter.reset()
        if self._limiter is not None:
            self._limiter.reset()
        self._clock = 0.0  # the limiter's time of the last frame, where frames come without one

    def retarget(
        self,
        hand,
        *,
        frame: Frame = "world",
        landmarks: Landmarks = "world",
        image_size: tuple[int, int] | None = None,
        timestamp: float | None = None,
        arrival: float | None = None,
    ) -> RetargetResult:
        """One hand — keypoints (21, 3) as ``read`` takes them, or a one-frame HandState — → joints,
        warm-started from this session's previous answer, filtered, then limited in velocity and acceleration.

        The limiter's time step runs on ``timestamp`` (the client's, s) when given, else on ``arrival`` (when
        the frame arrived, for a live stream), else one frame at the filter's ``rate_hz`` after the last."""
        state = self._mapper.read(hand, frame=frame, landmarks=landmarks, image_size=image_size)
        if not state.single:
            got = state.p_wrist_keypoints.shape if state.p_wrist_keypoints is not None else f"{len(state)} frames"
            raise InvalidInput(f"keypoints: the streaming path takes one hand (21, 3), got {got}")
        step, previous = self._mapper.step(state, self._previous if self._warm_start else None)
        self._previous = previous
        q_raw = step.qpos.copy()
        q = self._filter(q_raw, timestamp)
        if not np.isfinite(q).all():  # odd timestamps can blow up one_euro's speed estimate: restart it
            self._filter.reset()
            q = self._filter(q_raw, timestamp)
        if self._limiter is not None:
            given = timestamp if timestamp is not None else arrival
            self._clock = self._clock + self._step_s if given is None else float(given)
            q = self._limiter(q, self._clock)
        return RetargetResult(
            qpos=q,
            cost=float(step.cost),
            iterations=int(step.iterations),
            converged=bool(step.converged),
            qpos_raw=q_raw,
        )


class MapperBase(ABC):
    """The shared part of every mapper; see the module docstring for what a subclass supplies."""

    KIND: ClassVar[str]  # the ``mapper:`` value of its configs
    Config: ClassVar[type[MapperConfig]]  # its typed config
    needs: ClassVar[frozenset[Part]] = frozenset({"keypoints"})
    SOLVER_OPTIONS: ClassVar[frozenset[str]] = frozenset()  # the batch options its ``solve_batch`` takes
    config: MapperConfig

    def __init__(self, config: MapperConfig, lower: np.ndarray, upper: np.ndarray):
        self.config = config
        self.lower, self.upper = lower, upper  # (N,) rad, joint_names order
        self._session = Session(self)

    @property
    def joint_names(self) -> list[str]:
        return list(self.config.joint_names)

    @functools.cached_property
    def velocity_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(v_max (N,) rad/s, a_max (N,) rad/s²): the config's ``limits``, else the URDF's ``<limit velocity>``
        (``DEFAULT_VELOCITY`` where it gives none) and that over ``RAMP_S``."""
        names, lim = self.joint_names, self.config.limits
        # the URDF only where the config leaves a joint's velocity to it
        given_all = isinstance(lim.velocity, (int, float)) or (isinstance(lim.velocity, dict)
                                                                and set(names) <= set(lim.velocity))  # fmt: skip
        urdf = np.zeros(len(names)) if given_all else read_urdf_velocities(self.config.urdf, names)
        try:
            v = per_joint(lim.velocity, names, np.where(urdf > 0, urdf, DEFAULT_VELOCITY), "velocity")
            return v, per_joint(lim.acceleration, names, v / RAMP_S, "acceleration")
        except ValueError as exc:
            raise ConfigError(f"{self.config.name}: {exc}") from None

    def limiter(self) -> CommandLimiter | None:
        """A new stream's command limiter; None where the config turns it off (``limits: {enabled: false}``)."""
        if not self.config.limits.enabled:
            return None
        v, a = self.velocity_limits
        return CommandLimiter(v, a, self.lower, self.upper, max_step_s=self.config.limits.max_step_s)

    @classmethod
    def load(cls, name_or_path: str | os.PathLike, **kwargs):
        """A config name from ``models/`` or a YAML path, of this mapper's kind; ``kwargs`` go to the mapper."""
        return cls(load_config(cls.Config, name_or_path), **kwargs)

    @abstractmethod
    def step(self, state: HandState, previous: Any) -> tuple[RetargetResult, Any]:
        """One streamed frame (a one-frame state) and what the previous frame left (None at the start) →
        its answer and what to hand the next frame."""

    @abstractmethod
    def solve_batch(self, state: HandState, **options) -> BatchResult:
        """T independent frames; ``options`` are the mapper's own (it refuses ones it does not know)."""

    def refuse_solver_options(self, options: dict) -> None:
        """InvalidInput naming the options given that this mapper does not take (``SOLVER_OPTIONS``); None and
        False count as not given, so one call may carry another mapper's options at their defaults."""
        given = sorted(k for k, v in options.items() if v not in (None, False) and k not in self.SOLVER_OPTIONS)
        if given:
            takes = ", ".join(sorted(self.SOLVER_OPTIONS)) or "no optimiser options"
            raise InvalidInput(f"{', '.join(given)}: the {self.KIND} mapper takes {takes}")

    def solve_sequence(self, state: HandState, **options) -> BatchResult:
        """T frames of a recording in time order, each warm-started from the one before, as a streaming
        session does (no output filter). Mappers with a faster way override this."""
        self.refuse_solver_options(options)
        previous, steps = None, []
        for t in range(len(state)):
            step, previous = self.step(state.frame(t), previous)
            steps.append(step)
        return BatchResult.stack(steps)

    def read(
        self, hand, *, frame: Frame = "world", landmarks: Landmarks = "world", image_size=None, needs=None
    ) -> HandState:
        """Validate an input: a HandState as it is, or keypoints (21, 3) / (T, 21, 3) (world or wrist frame,
        world or image landmarks) read into one; completed where a part of ``needs`` (default the mapper's)
        can be derived (``handretarget.human.derive.complete``), refused if one is still missing."""
        if isinstance(hand, HandState):
            if hand.side != self.config.hand:
                raise InvalidInput(f"hand: a {hand.side} hand; {self.config.name} follows a {self.config.hand} hand")
            state = hand
        else:
            state = read_hand_state(hand, self.config.hand, frame=frame, landmarks=landmarks, image_size=image_size)
        needs = self.needs if needs is None else needs
        state = complete(state, needs)  # e.g. joint angles fitted to keypoints
        state.require(needs, f"the {self.KIND} mapper ({self.config.name})")
        return state

    def to_wrist_keypoints(self, keypoints, *, frame: Frame = "world", landmarks: Landmarks = "world", image_size=None):
        """Validate and convert to (T, 21, 3) float64 metres in the human wrist frame; and ``single``."""
        state = self.read(keypoints, frame=frame, landmarks=landmarks, image_size=image_size)
        return state.p_wrist_keypoints, state.single

    def new_session(self, filter: FilterParams | None = None, *, warm_start: bool = True) -> Session:
        """A stream of its own: warm start and output filter (the config's unless ``filter`` is given)."""
        return Session(self, filter, warm_start=warm_start)

    def reset(self) -> None:
        """Forget the default session's warm start and filter state."""
        self._session.reset()

    def retarget(self, hand, **kwargs) -> RetargetResult:
        """One hand on the default session; see ``Session.retarget``."""
        return self._session.retarget(hand, **kwargs)

    def retarget_batch(
        self,
        hand,
        *,
        frame: Frame = "world",
        landmarks: Landmarks = "world",
        image_size: tuple[int, int] | None = None,
        sequence: bool = False,
        **options,
    ) -> BatchResult:
        """T hands (T, 21, 3) or a T-frame HandState → (T, N), all at once (independent frames).

        ``sequence``: the frames are a recording in time order, each warm-started from the previous answer
        as a streaming session does (no output filter). ``options``: the mapper's own (``solve_batch``)."""
        state = self.read(hand, frame=frame, landmarks=landmarks, image_size=image_size)
        if sequence:
            return self.solve_sequence(state, **options)
        return self.solve_batch(state, **options)
