"""Check a joint trajectory on the simulated hand before it goes to hardware.

Self-collisions are measured at the commanded pose itself (a kinematic copy of the hand), so a bad command
is seen even when the physics would have pushed the fingers apart; tracking is measured on a second copy
driven by position control at the trajectory's frame rate, as the real motors would be. Objects, if given,
are fixed in the driven copy's world (base frame): its contacts with them, and their normal forces, are
what the commanded motion presses into them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.sim.contacts import Contact, contacts_between
from handretarget.sim.hand import Collision, SimHand
from handretarget.sim.objects import ObjectSpec, spawn_object
from handretarget.sim.params import SimParams


@dataclass(frozen=True)
class FrameCheck:
    collisions: list[Collision]  # deepest first
    limit_margin: float  # rad, min over joints of the distance to the nearer limit; negative = outside
    tracking_error: float  # rad, max |reached − commanded| after one frame of position control
    contacts: dict[str, list[Contact]] = field(default_factory=dict)  # object name → the driven hand's contacts


@dataclass(frozen=True)
class CheckReport:
    joint_names: list[str]
    frames: list[FrameCheck] = field(default_factory=list)

    def summary(self) -> dict:
        """JSON-ready totals: collision frames, the pairs seen with their deepest penetration, limits, tracking."""
        pairs: dict[str, float] = {}
        for f in self.frames:
            for c in f.collisions:
                key = f"{c.link_a}|{c.link_b}"
                pairs[key] = max(pairs.get(key, 0.0), c.depth)
        objects = sorted({name for f in self.frames for name in f.contacts})
        touched = {
            name: {
                "frames": sum(bool(f.contacts.get(name)) for f in self.frames),
                "max_normal_force_n": round(
                    max(sum(c.normal_force for c in f.contacts.get(name, [])) for f in self.frames), 3
                ),
            }
            for name in objects
        }
        margins = np.array([f.limit_margin for f in self.frames])
        tracking = np.array([f.tracking_error for f in self.frames])
        return {
            "frames": len(self.frames),
            "self_collision_frames": sum(bool(f.collisions) for f in self.frames),
            "colliding_pairs_max_depth_mm": {k: round(v * 1e3, 2) for k, v in sorted(pairs.items())},
            "limit_violation_frames": int((margins < 0).sum()),
            "min_limit_margin_rad": float(margins.min()),
            "tracking_error_rad": {"median": float(np.median(tracking)), "max": float(tracking.max())},
            **({"object_contacts": touched} if objects else {}),
        }


def check_trajectory(
    urdf: str | Path,
    joint_names: Sequence[str],
    qpos: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    params: SimParams | None = None,
    objects: Sequence[tuple[ObjectSpec, np.ndarray]] = (),
    *,
    held: Sequence[str] = (),
) -> CheckReport:
    """qpos (T, N) rad in ``joint_names`` order → one FrameCheck per frame. ``objects``: (spec, p_base (3,))
    pairs, each object fixed with its footprint centre there (its own z up = the base's z). ``held``: the
    config's held joints, fixed at 0 in both copies."""
    params = params or SimParams()
    q = np.asarray(qpos, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != len(joint_names) or q.shape[0] == 0:
        raise InvalidInput(f"qpos: expected shape (T, {len(joint_names)}), got {q.shape}")
    if not np.isfinite(q).all():
        raise InvalidInput(f"qpos: {int((~np.isfinite(q)).any(1).sum())} frame(s) hold NaN or inf")
    steps = max(1, round(1.0 / (params.frame_rate * params.timestep)))
    report = CheckReport(joint_names=list(joint_names))
    with SimHand(urdf, joint_names, params, held=held) as pose, SimHand(urdf, joint_names, params, held=held) as driven:
        driven.reset(np.clip(q[0], lower, upper))
        bodies = {}
        for spec, p_base in objects:
            if spec.name in bodies:
                raise InvalidInput(f"objects: {spec.name!r} given twice")
            bodies[spec.name] = spawn_object(driven.client, spec, (0.0, 0.0), 0.0, p_world=p_base, fixed=True)
        for q_cmd in q:
            pose.reset(q_cmd)
            reached = driven.drive(q_cmd, steps)
            report.frames.append(
                FrameCheck(
                    collisions=pose.self_collisions(),
                    limit_margin=float(np.minimum(q_cmd - lower, upper - q_cmd).min()),
                    tracking_error=float(np.abs(reached - q_cmd).max()),
                    contacts={
                        name: contacts_between(driven.client, driven.body, body, driven.link_names)
                        for name, body in bodies.items()
                    },
                )
            )
    return report
