"""The delay experiment: grasp and lift an object over a delayed link, with and without the predictive display.

A simulated operator closes a human hand (the power synergy of ``handretarget.human.grasp_demo``); the five-to-three
mapper turns it into the three-finger hand's joints; the hand hangs palm down above an object on a table.
The operator locks the closure once the hand holds the object with all three fingers and their virtual
contact forces balance (``GraspCheck`` with F_ext = 0), then lifts the base 12 cm.

- ``direct``: no local model. The operator sees only the slave's states, through the downlink, and works as
  one does under seconds of delay: move and wait — close by one step, wait until the slave's answer to that
  command (plus a settle) comes back, look, decide.
- ``predictive``: the operator watches the master scene, which answers at once, closes continuously and lifts
  as soon as the master shows a firm grasp; the slave follows the same commands later. The master's model of
  the remote object is off by the trial's pose error, so the prediction can be wrong.

Success: the slave's object stays ≥ 5 cm above its start for 2 s. Time: the operator's clock when the slave's
object first reaches 5 cm (the slave's clock is the operator's, delayed). Trials give up at ``TIME_LIMIT_S``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.grasp_demo import synergy
from handretarget.human.hand_model import HumanHandModel
from handretarget.retarget.base import Mapper
from handretarget.robot.three_finger import N_FINGERS
from handretarget.teleop.delay import DelayGenerator, DelayParams
from handretarget.teleop.predictive import Teleop
from handretarget.teleop.scene import Command, SceneState, workspace

MODES = ("direct", "predictive")
CLOSE_RATE = 0.5  # closure per second, predictive operator
STEP = 0.1  # closure per move, direct operator
SETTLE_TICKS = 10  # control periods the direct operator waits after its command's answer arrives
FIRM_TICKS = 5  # consecutive firm-looking states before the operator locks
SQUEEZE = 0.15  # closure added past the first firm contact before locking
LIFT_M, LIFT_SPEED = 0.12, 0.05  # m, m/s
SUCCESS_LIFT_M, HOLD_S = 0.05, 2.0
TIME_LIMIT_S = 60.0
POSE_ERROR_M = 0.005  # σ per horizontal axis of the remote object's place against the operator's model


@dataclass(frozen=True)
class DelayTrial:
    mode: str
    seed: int
    success: bool
    time_s: float | None  # operator's clock when the slave's object first reached SUCCESS_LIFT_M
    locked_closure: float | None  # where the operator locked (None: never)
    mean_delay_s: float  # the uplink packets' mean delay


def _firm(state: SceneState) -> bool:
    """What the operator locks on: all three fingers on the object. (The grasp check's residuals are no lock
    signal while the object rests on the table: the table's reaction is outside the balance.)"""
    return state.fingers_in_contact == N_FINGERS


class _Operator:
    """The operator's plan, one control period at a time: close, see all three fingers on the object for
    ``FIRM_TICKS`` states in a row, squeeze ``SQUEEZE`` further, lock, lift."""

    def __init__(self, mapper: Mapper, p_world_base0: np.ndarray):
        self.mapper, self.p0, self.model = mapper, p_world_base0, HumanHandModel()
        self.closure, self.firm = 0.0, 0
        self.locked_at: float | None = None  # the closure it locked at
        self.lift_from: float | None = None  # s, when it began to lift

    def qpos(self) -> np.ndarray:
        p_wrist = self.model.keypoints(synergy("power", self.model, self.closure)[0])
        return self.mapper.retarget_batch(p_wrist[None], frame="wrist").qpos[0]

    def base(self, t: float) -> np.ndarray:
        dz = 0.0 if self.lift_from is None else min(LIFT_M, LIFT_SPEED * (t - self.lift_from))
        return self.p0 + [0.0, 0.0, dz]

    def observe(self, state: SceneState) -> None:
        self.firm = self.firm + 1 if _firm(state) else 0

    def decide(self, t: float) -> bool:
        """Lock and lift if the states seen say firm; True when it did."""
        if self.lift_from is None and self.firm >= FIRM_TICKS:
            self.closure = min(1.0, self.closure + SQUEEZE)
            self.locked_at, self.lift_from = self.closure, t
        return self.lift_from is not None


def run_delay_trial(mapper: Mapper, mode: str, seed: int, delay: DelayParams | None = None) -> DelayTrial:
    """One trial (see the module docstring); ``seed`` sets the delays and the object's pose error."""
    if mode not in MODES:
        raise InvalidInput(f"mode: {mode!r} is not one of {list(MODES)}")
    if not 0 <= seed < 2**31:
        raise InvalidInput(
            f"seed: {seed!r}; expected 0 ≤ seed < 2**31 (the link's two generators use 2·seed, 2·seed + 1)"
        )
    delay = delay or DelayParams()
    rng = np.random.default_rng(seed)
    error_xy = tuple(rng.normal(0.0, POSE_ERROR_M, 2))
    sim = mapper.config.sim
    master = workspace(mapper) if mode == "predictive" else None
    teleop = Teleop(
        master, workspace(mapper, error_xy),
        DelayGenerator(delay.model_copy(update={"seed": 2 * seed})),
        DelayGenerator(delay.model_copy(update={"seed": 2 * seed + 1})),
    )  # fmt: skip
    op = _Operator(mapper, teleop.slave.p_world_base0)
    dt = 1.0 / sim.frame_rate
    waiting_for, seen = -1, None  # direct: the command whose answer the operator waits for; the last answer
    try:
        for seq in range(int(TIME_LIMIT_S * sim.frame_rate)):
            t = seq * dt
            if mode == "direct" and op.lift_from is None and (seq == 0 or seen is not None and seen.seq >= waiting_for):
                if not op.decide(t) and op.closure < 1.0:  # not firm yet: one more step, then wait again
                    op.closure = min(1.0, op.closure + STEP)
                    waiting_for = seq + SETTLE_TICKS
            elif mode == "predictive" and not op.decide(t):
                op.closure = min(1.0, op.closure + CLOSE_RATE * dt)
            local = teleop.send(Command(seq, t, op.qpos(), op.base(t)))
            if local is not None:
                op.observe(local)
            for seen in teleop.advance(t):
                if mode == "direct":
                    op.observe(seen)
            if _held(teleop):
                break
    finally:
        for s in (master, teleop.slave):
            if s is not None:
                s.close()
    lifts = [(step.delivered.t_release, step.state.lift_m) for step in teleop.slave_log]
    reached = [t for t, z in lifts if z >= SUCCESS_LIFT_M]
    delays = [step.delivered.delay_s for step in teleop.slave_log]
    return DelayTrial(
        mode, seed, _held(teleop), reached[0] if reached else None, op.locked_at,
        float(np.mean(delays)) if delays else float("nan"),
    )  # fmt: skip


def _held(teleop: Teleop) -> bool:
    """The slave's object has stayed ≥ SUCCESS_LIFT_M for the last HOLD_S of slave time."""
    log = teleop.slave_log
    n = round(HOLD_S * teleop.slave.hand.params.frame_rate)
    return len(log) >= n and all(log[-k].state.lift_m >= SUCCESS_LIFT_M for k in range(1, n + 1))


@dataclass(frozen=True)
class DelayRow:
    mode: str
    trials: int
    successes: int
    mean_time_s: float | None
    mean_locked_closure: float | None


def summarise_delay(results: list[DelayTrial]) -> list[DelayRow]:
    rows = []
    for mode in MODES:
        mine = [r for r in results if r.mode == mode]
        if not mine:
            continue
        times = [r.time_s for r in mine if r.success and r.time_s is not None]
        locks = [r.locked_closure for r in mine if r.locked_closure is not None]
        rows.append(DelayRow(
            mode, len(mine), sum(r.success for r in mine), float(np.mean(times)) if times else None,
            float(np.mean(locks)) if locks else None,
        ))  # fmt: skip
    return rows
