"""Settings of the PyBullet check environment (a ``sim:`` section in a robot config), and of the grasp check
(``handretarget.sim.grasp_check``; a ``grasp:`` section in a five-to-three config)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, field_validator


class SimParams(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    timestep: float = Field(1.0 / 240.0, gt=0, description="Physics step (s); PyBullet's default.")
    frame_rate: float = Field(
        30.0, gt=0, description="Rate (Hz) of the commanded trajectory: 1/(rate·timestep) physics steps a frame."
    )
    position_gain: float = Field(0.5, gt=0, description="Position-control gain (PyBullet positionGain).")
    velocity_gain: float = Field(1.0, ge=0, description="Velocity-control gain (PyBullet velocityGain).")
    max_force: float = Field(0.7, gt=0, description="Joint torque limit (N·m), about an Allegro motor's.")
    friction: float = Field(
        1.0, gt=0, description="Lateral friction of the hand's links (rubber pads), moving base only."
    )
    base_max_force: float = Field(500.0, gt=0, description="Force (N) with which the moving base holds its pose.")
    collision_margin: float = Field(0.0, ge=0, description="Link pairs closer than this (m) count as colliding.")
    missing_link_mass: float = Field(
        0.03, gt=0, description="Mass (kg) given to a link the URDF gives no <inertial> (PyBullet would give it 1 "
        "kg, which the joints' torque limit cannot hold up); its inertia that of a 2 cm solid sphere of it.",
    )
    ignore_collisions: tuple[tuple[str, str], ...] = Field(
        (), description="Link pairs (either order) that are always in contact, e.g. links that overlap at rest "
        "(MoveIt's disable_collisions): never reported as self-colliding, and free to overlap in the physics. "
        "Links joined by a joint are never checked anyway.",
    )

    @field_validator("ignore_collisions", mode="before")
    @classmethod
    def _names_as_text(cls, value):
        """YAML reads an unquoted link name such as 0 as a number; a name is its text."""
        if isinstance(value, (list, tuple)):
            return tuple(
                tuple(str(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x for x in pair)
                if isinstance(pair, (list, tuple)) else pair
                for pair in value
            )
        return value

    @field_validator("ignore_collisions")
    @classmethod
    def _two_links(cls, pairs: tuple[tuple[str, str], ...]) -> tuple[tuple[str, str], ...]:
        twice = [a for a, b in pairs if a == b]
        if twice:
            raise ValueError(f"ignore_collisions: {twice} paired with itself; each pair names two different links")
        return pairs


class GraspCheckParams(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    k_p: float = Field(2000.0, ge=0, description="Virtual contact stiffness (N/m) on the penetration depth.")
    k_d: float = Field(20.0, ge=0, description="Virtual contact damping (N·s/m) on the normal velocity.")
    max_force_residual: float = Field(0.5, gt=0, description="Stable when |ΣF + F_ext| (N) is below this.")
    max_moment_residual: float = Field(
        0.02, gt=0, description="Stable when |Σr×F + M_ext| (N·m, about the centre of mass) is below this."
    )
    friction: bool = Field(True, description="Add the solver's friction forces to the virtual normal forces.")
