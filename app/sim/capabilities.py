"""What a robot config may carry for the simulated hand beyond the fields every config has: a caller asks the
type (``isinstance(config, HasWristFrame)``), never the attribute. The configs implement these by their fields
(vector, Cartesian and hybrid configs a wrist frame; five-to-three configs a grasp section)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from handretarget.sim.params import GraspCheckParams


@runtime_checkable
class HasWristFrame(Protocol):
    """Places the human wrist frame on the robot: where renders and the viewer look from."""

    @property
    def wrist_link(self) -> str: ...

    @property
    def R_robot_human_rpy(self) -> tuple[float, float, float]:
        """Roll-pitch-yaw (rad) taking human wrist-frame vectors into the ``wrist_link`` frame."""
        ...


@runtime_checkable
class HasGrasp(Protocol):
    """The virtual contact forces and stability thresholds the grasp check and the teleop scenes judge by."""

    @property
    def grasp(self) -> GraspCheckParams: ...
