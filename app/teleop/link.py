"""One live teleoperation link: a stream's commands in, the predictive display (master), the delayed remote
hand (slave), and optionally the UDP output of the commands the slave executes. The hand is solved on the
stream (``handretarget.stream.Stream``), as on every route; the link holds only what the delay holds.

Used by the WebSocket ``/v1/teleop``; the clock is the caller's ``t`` (seconds, never backwards), or the
seconds since the link began.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.retarget.base import RetargetResult
from handretarget.teleop.delay import DelayGenerator, DelayParams
from handretarget.teleop.predictive import Teleop
from handretarget.teleop.scene import Command, SceneState, workspace
from handretarget.teleop.udp import UdpSender

MAX_BASE_OFFSET_M = 0.3  # how far a client may move the hand's base from its start, per axis


@dataclass(frozen=True)
class TeleopStep:
    seq: int
    t: float
    master: SceneState | None  # the predictive display's answer to it (None without a display)
    slave: SceneState | None  # the remote hand's latest state, as executed by t (None before any)
    feedback: SceneState | None  # the latest remote state that has come back to the operator by t
    in_flight: int  # commands on their way up
    result: RetargetResult  # the command sent (qpos) and the solve that gave it


class TeleopLink:
    def __init__(self, mapper, delay: DelayParams, *, display: bool = True, udp: UdpSender | None = None):
        self.mapper, self.udp = mapper, udp
        up = DelayGenerator(delay)
        down = DelayGenerator(delay.model_copy(update={"seed": (delay.seed + 1) % 2**32}))
        master = workspace(mapper) if display else None
        try:
            slave = workspace(mapper)
        except BaseException:
            if master is not None:
                master.close()
            raise
        self.teleop = Teleop(master, slave, up, down, keep=1)
        self._start = time.monotonic()
        self._seq = 0
        self._t: float | None = None  # the last command's time
        self._feedback: SceneState | None = None

    def clock(self, t: float | None = None, base=None) -> tuple[float, np.ndarray]:
        """The next command's time (``t``, or seconds since the link began) and base offset, checked before
        the hand is solved: ``base`` (3,) m moves the hand's base from its start."""
        t = time.monotonic() - self._start if t is None else float(t)
        if not np.isfinite(t) or (self._t is not None and t < self._t):
            raise InvalidInput(f"t: {t!r} s; the session clock must be finite and never go back (last {self._t})")
        offset = np.zeros(3) if base is None else np.asarray(base, dtype=np.float64)
        if offset.shape != (3,) or not np.isfinite(offset).all() or np.abs(offset).max() > MAX_BASE_OFFSET_M:
            raise InvalidInput(f"base: expected 3 finite offsets (m) within ±{MAX_BASE_OFFSET_M}, got {base!r}")
        return t, offset

    def send(self, result: RetargetResult, t: float, offset: np.ndarray) -> TeleopStep:
        """The command of ``result`` (solved at ``clock``'s ``t``), sent up the delayed link."""
        q = result.qpos
        cmd = Command(self._seq, t, q, self.teleop.slave.p_world_base0 + offset)
        self._seq, self._t = self._seq + 1, t
        master = self.teleop.send(cmd)
        for state in self.teleop.advance(t):
            self._feedback = state
        if self.udp is not None:
            for s in self.teleop.last_executed:
                self.udp.update(s.delivered.packet.seq, s.delivered.t_release, s.delivered.packet.qpos)
        log = self.teleop.slave_log
        slave = log[-1].state if log else None
        return TeleopStep(cmd.seq, t, master, slave, self._feedback, self.teleop.uplink.pending, result)

    def close(self) -> None:
        for s in (self.teleop.master, self.teleop.slave):
            if s is not None:
                s.close()
        if self.udp is not None:
            self.udp.close()


def state_json(s: SceneState | None) -> dict | None:
    if s is None:
        return None
    g = s.grasp
    return {
        "seq": s.seq, "qpos": [float(x) for x in s.qpos], "lift_m": s.lift_m,
        "fingers_in_contact": s.fingers_in_contact,
        "grasp": {"stable": g.stable, "force_residual_n": g.force_residual, "moment_residual_nm": g.moment_residual,
                  "contacts": g.contacts},
    }  # fmt: skip
