"""Grasp stability from the hand's contacts on an object: virtual contact forces and the wrench residuals.

Each contact i pushes the object with a virtual normal force F_i = −k_p·d_i − k_d·v_i along −n_i (d the
signed distance, negative in penetration; v its rate, the normal relative velocity; n from the object toward
the hand), clamped at zero because a contact cannot pull, plus the solver's friction force on the object. The
grasp is stable when the net wrench on the object about its centre of mass, with the external load,

    |Σ F_i + F_ext|   and   |Σ r_i × F_i + M_ext|     (r_i = p_i − p_com)

are both below thresholds. F_ext defaults to the object's weight (m·g); M_ext to zero (gravity acts at the
centre of mass). When stable, a caller may lock the posture and lift (see the delay experiment).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handretarget.sim.contacts import Contact
from handretarget.sim.params import GraspCheckParams

GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class GraspCheck:
    forces_world: np.ndarray  # (C, 3) N, each contact's force on the object
    force_residual: float  # N, |Σ F_i + F_ext|
    moment_residual: float  # N·m, |Σ r_i × F_i + M_ext|
    stable: bool
    contacts: int


def virtual_force(c: Contact, params: GraspCheckParams) -> np.ndarray:
    """(3,) N on the object from one contact: the normal spring-damper, then the friction if enabled."""
    magnitude = max(0.0, params.k_p * c.depth - params.k_d * c.normal_velocity)  # d = −depth
    force = -magnitude * np.asarray(c.normal_world, dtype=np.float64)
    if params.friction and c.friction_world is not None:
        force = force - c.friction_world  # the solver reports friction on the hand; the object gets the reverse
    return force


def check_grasp(
    contacts: list[Contact],
    p_world_com: np.ndarray,
    params: GraspCheckParams,
    *,
    mass_kg: float | None = None,
    F_ext: np.ndarray | None = None,
    M_ext: np.ndarray | None = None,
) -> GraspCheck:
    """The residuals of the object's wrench balance; ``F_ext`` defaults to the weight of ``mass_kg``."""
    if F_ext is None:
        F_ext = np.zeros(3) if mass_kg is None else mass_kg * GRAVITY
    M_ext = np.zeros(3) if M_ext is None else np.asarray(M_ext, dtype=np.float64)
    forces = np.array([virtual_force(c, params) for c in contacts]).reshape(-1, 3)
    r = np.array([c.p_world for c in contacts], dtype=np.float64).reshape(-1, 3) - np.asarray(p_world_com)
    f_res = float(np.linalg.norm(forces.sum(0) + F_ext))
    m_res = float(np.linalg.norm(np.cross(r, forces).sum(0) + M_ext))
    stable = bool(contacts) and f_res < params.max_force_residual and m_res < params.max_moment_residual
    return GraspCheck(forces, f_res, m_res, stable, len(contacts))
