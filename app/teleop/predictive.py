"""The predictive display: the operator's commands drive a local (master) scene at once and reach the remote
(slave) scene through the delayed uplink; the slave's states come back through a delayed downlink.

The slave applies each command packet for one control period, in order, when it arrives (the FIFO of
``DelayLine`` never reorders), so its joint sequence is the master's — shifted by each packet's delay — when
both scenes start alike. Where the master's model of the remote scene is wrong (``TeleopScene`` built with
another object pose), the two diverge; that is what the delay experiment measures.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from app.teleop.delay import DelayLine, DelaySource, Delivered
from app.teleop.scene import Command, SceneState, TeleopScene


@dataclass
class SlaveStep:
    """One command executed on the slave: the packet as delivered, and the state it left."""

    delivered: Delivered[Command]
    state: SceneState


@dataclass
class Teleop:
    """``master`` may be None (operating directly on delayed feedback, without a predictive display)."""

    master: TeleopScene | None
    slave: TeleopScene
    uplink_delays: DelaySource
    downlink_delays: DelaySource
    slave_log: list[SlaveStep] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.uplink: DelayLine[Command] = DelayLine(self.uplink_delays)
        self.downlink: DelayLine[SceneState] = DelayLine(self.downlink_delays)

    def send(self, cmd: Command) -> SceneState | None:
        """The operator sends ``cmd`` at ``cmd.t``: the master (if any) follows at once; the answer is its state."""
        self.uplink.send(cmd, cmd.t)
        return None if self.master is None else self.master.apply(cmd)

    def advance(self, now: float) -> list[SceneState]:
        """Run the link up to ``now``: the slave executes every command released by then (in order), sends its
        states down; returns the slave states that reach the operator by ``now``."""
        for d in self.uplink.receive(now):
            state = self.slave.apply(d.packet)
            self.slave_log.append(SlaveStep(d, state))
            self.downlink.send(state, d.t_release)
        return [d.packet for d in self.downlink.receive(now)]
