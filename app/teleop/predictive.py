"""The predictive display: the operator's commands drive a local (master) scene at once and reach the remote
(slave) scene through the delayed uplink; the slave's states come back through a delayed downlink.

The slave applies each command packet for one control period, in order, when it arrives (the FIFO of
``DelayLine`` never reorders), so its joint sequence is the master's — shifted by each packet's delay — when
both scenes start alike. Where the master's model of the remote scene is wrong (``TeleopScene`` built with
another object pose), the two diverge; that is what the delay experiment measures.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from handretarget.teleop.delay import DelayLine, DelaySource, Delivered
from handretarget.teleop.scene import Command, SceneState, TeleopScene


@dataclass
class SlaveStep:
    """One command executed on the slave: the packet as delivered, and the state it left."""

    delivered: Delivered[Command]
    state: SceneState


@dataclass
class Teleop:
    """``master`` may be None (operating directly on delayed feedback, without a predictive display).
    ``keep``: how many of the slave's latest steps ``slave_log`` holds (None: all, for a bounded trial; a live
    session keeps a few, or its log would grow by one step per command for as long as it runs)."""

    master: TeleopScene | None
    slave: TeleopScene
    uplink_delays: DelaySource
    downlink_delays: DelaySource
    keep: int | None = None
    slave_log: deque[SlaveStep] = field(init=False)
    last_executed: list[SlaveStep] = field(init=False, default_factory=list)  # by the latest ``advance``

    def __post_init__(self) -> None:
        self.slave_log = deque(maxlen=self.keep)
        self.uplink: DelayLine[Command] = DelayLine(self.uplink_delays)
        self.downlink: DelayLine[SceneState] = DelayLine(self.downlink_delays)

    def send(self, cmd: Command) -> SceneState | None:
        """The operator sends ``cmd`` at ``cmd.t``: the master (if any) follows at once; the answer is its state."""
        self.uplink.send(cmd, cmd.t)
        return None if self.master is None else self.master.apply(cmd)

    def advance(self, now: float) -> list[SceneState]:
        """Run the link up to ``now``: the slave executes every command released by then (in order), sends its
        states down; returns the slave states that reach the operator by ``now``."""
        self.last_executed = []
        for d in self.uplink.receive(now):
            step = SlaveStep(d, self.slave.apply(d.packet))
            self.slave_log.append(step)
            self.last_executed.append(step)
            self.downlink.send(step.state, d.t_release)
        return [d.packet for d in self.downlink.receive(now)]
