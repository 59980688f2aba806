"""Batched analytic forward kinematics and point Jacobians for a tree of revolute/prismatic joints.

Joints are stored level by level (level = number of movable ancestors) in *slots*. All local joint
transforms are built in one batched op, then composed level by level, so the Python loop runs over the tree
depth (4 for the Allegro), not over joints; torch's per-op cost, not arithmetic, dominates a single-frame
solve. Everything is expressed in the robot's wrist frame.

A slot is one movable joint of the tree: an actuated joint (a qpos column) or a ``<mimic>`` joint, whose
angle is ``multiplier·q[its column] + offset``. Derivatives are taken per slot and summed into the columns
(∂p/∂q_c = Σ_{s driven by c} multiplier_s·∂p/∂θ_s), so a coupled finger's Jacobian and Hessian stay exact.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch


@dataclass(frozen=True)
class KinematicModel:
    """Constants of one robot; build with ``handretarget.robot.urdf.load_kinematic_model``. N joints, P points."""

    joint_names: tuple[str, ...]  # qpos order
    lower: torch.Tensor  # (N,) qpos order
    upper: torch.Tensor  # (N,)
    link_names: tuple[str, ...]  # the points this model computes, in order
    slot_names: tuple[str, ...]  # (S,) the joint of each slot (slots are level-major); S ≥ N with mimics
    slot_q: torch.Tensor  # (S,) long: qpos column driving each slot
    slot_mult: torch.Tensor  # (S,) θ_s = slot_mult·q[slot_q] + slot_offset (1 and 0 for an actuated joint)
    slot_offset: torch.Tensor  # (S,)
    q_slot: torch.Tensor  # (N,) long: each qpos column's own slot
    slot_map: torch.Tensor  # (S, N) ∂θ/∂q: slot_mult at [s, slot_q[s]]
    T_wrist_root: torch.Tensor  # (4, 4) the URDF root link in the wrist frame
    T_parent_joint: torch.Tensor  # (S, 4, 4) each joint frame in its parent movable frame, at q = 0
    K: torch.Tensor  # (S, 4, 4) skew(axis) padded (zero for prismatic joints)
    K2: torch.Tensor  # (S, 4, 4) skew(axis)² padded
    Pz: torch.Tensor  # (S, 4, 4) axis in the translation column (prismatic joints only)
    axis: torch.Tensor  # (S, 3) unit axis in the joint frame
    levels: tuple[tuple[int, int, torch.Tensor | None], ...]  # (first slot, end slot, parent frames or None)
    point_frame: torch.Tensor  # (P,) long: frame each point rides on (0 = root, 1 + slot)
    p_frame_point: torch.Tensor  # (P, 4) homogeneous point in that frame
    ancestor: torch.Tensor  # (P, S) float: 1 where the slot's joint moves the point
    upstream: torch.Tensor  # (S, S) float: 1 where slot a is a revolute joint and b or an ancestor of b
    prismatic: torch.Tensor  # (S,) bool
    any_prismatic: bool
    any_mimic: bool  # S > N

    @property
    def n_slots(self) -> int:
        return len(self.slot_names)

    def slot_angles(self, q: torch.Tensor) -> torch.Tensor:
        """q (B, N) → every movable joint's value (B, S), slot order."""
        q_s = q.index_select(1, self.slot_q)
        return q_s * self.slot_mult + self.slot_offset if self.any_mimic else q_s

    def to_columns(self, x: torch.Tensor) -> torch.Tensor:
        """Per-slot derivatives (..., S) → per-qpos-column (..., N): Σ over the slots each column drives."""
        return x @ self.slot_map if self.any_mimic else x.index_select(-1, self.q_slot)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def to(self, dtype: torch.dtype | None = None, device: torch.device | str | None = None) -> KinematicModel:
        def cv(x):
            if isinstance(x, torch.Tensor):
                return x.to(dtype=dtype if x.is_floating_point() and dtype else x.dtype, device=device or x.device)
            if isinstance(x, tuple) and x and isinstance(x[0], tuple):
                return tuple((a, b, None if p is None else cv(p)) for a, b, p in x)
            return x

        return KinematicModel(**{f.name: cv(getattr(self, f.name)) for f in fields(self)})


def forward_points(model: KinematicModel, q: torch.Tensor, jacobian: bool = True):
    """q: (B, N) qpos → p_wrist_points (B, P, 3) and, if asked, (J, axes).

    J (B, P, 3, N) = ∂p/∂q in qpos order; axes (B, N, 3) each actuated joint's unit axis in the wrist frame.
    """
    p, J, axes = slot_kinematics(model, q, jacobian)
    if not jacobian:
        return p, None, None
    return p, model.to_columns(J), axes.index_select(1, model.q_slot)


def slot_kinematics(model: KinematicModel, q: torch.Tensor, jacobian: bool = True):
    """q: (B, N) qpos → p_wrist_points (B, P, 3) and, if asked, (J_s, axes_s) per slot: J_s (B, P, 3, S) =
    ∂p/∂θ_s, axes_s (B, S, 3) each slot's unit axis in the wrist frame, which with J_s gives the second
    derivatives (see ``handretarget.objective.cost``)."""
    B = q.shape[0]
    q_s = model.slot_angles(q)
    s = torch.sin(q_s)[..., None, None]
    c = torch.cos(q_s)[..., None, None]
    M = model.K * s + model.K2 * (1.0 - c)  # Rodrigues: R(q) = I + sK + (1 − c)K²
    if model.any_prismatic:
        M = M + model.Pz * q_s[..., None, None]
    A = model.T_parent_joint + model.T_parent_joint @ M  # (B, N, 4, 4) local transforms
    frames = [model.T_wrist_root.expand(B, 1, 4, 4)]
    for first, end, parent in model.levels:
        T_parent = frames[-1] if parent is None else torch.cat(frames, 1).index_select(1, parent)
        frames.append(T_parent @ A[:, first:end])
    T_all = torch.cat(frames, 1)  # (B, 1 + N, 4, 4): root, then each joint's child frame
    p_points = (T_all.index_select(1, model.point_frame) @ model.p_frame_point.unsqueeze(-1))[..., :3, 0]
    if not jacobian:
        return p_points, None, None
    T_joints = T_all[:, 1:]
    axis_w = (T_joints[..., :3, :3] @ model.axis.unsqueeze(-1)).squeeze(-1)  # (B, S, 3): R(q) keeps its axis
    lever = p_points.unsqueeze(2) - T_joints[:, None, :, :3, 3]  # (B, P, S, 3)
    axis_b = axis_w.unsqueeze(1).expand_as(lever)
    J = torch.linalg.cross(axis_b, lever, dim=-1)
    if model.any_prismatic:
        J = torch.where(model.prismatic[None, None, :, None], axis_b, J)
    J = J * model.ancestor[None, :, :, None]
    return p_points, J.transpose(2, 3), axis_w
