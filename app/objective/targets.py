"""Human keypoints → per-frame target vectors and weights (the f(d) and w(d) of the objective).

S1 = finger→thumb vectors; a finger pinches when its human distance d ≤ ε. S2 = finger→finger vectors;
one is active when both of its fingers pinch, and then its target length is η, so two fingers pinching the
same thumb keep apart instead of colliding.

``build_targets`` is written once for numpy arrays and torch tensors alike (it uses only operations both
share), so the compiled CPU path builds targets without torch's per-op cost and the torch path keeps them on
its device.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Generic, TypeVar

import numpy as np
import torch

from handretarget.objective.params import ObjectiveParams

# The kind of array a vector set and its targets hold: tensors (the torch solver) or numpy (the compiled one).
ArrayT = TypeVar("ArrayT", torch.Tensor, np.ndarray)


@dataclass(frozen=True)
class VectorSet(Generic[ArrayT]):
    """Constants that say which points each target vector joins; V vectors, P robot points."""

    names: tuple[str, ...]
    D_robot: ArrayT  # (V, P): r = D_robot @ p_wrist_points (+1 at the head, −1 at the tail)
    D_human: ArrayT  # (V, 21): r* = D_human @ p_wrist_keypoints
    R_robot_human: ArrayT  # (3, 3)
    is_s1: ArrayT  # (V,) bool
    is_s2: ArrayT  # (V,) bool
    s2_fingers: ArrayT  # (V, 2) long: the s1 vectors of an s2 vector's two fingers (0 elsewhere)
    factor: ArrayT  # (V,) the config's per-vector weight, on both the distance and the angle weight
    floor: ArrayT  # (V,) m, a keep-apart row's least distance; 0 on a target vector
    floor_weight: ArrayT  # (V,) weight of a keep-apart row's w·(m − ‖r‖)²; 0 on a target vector
    apart_by: ArrayT  # (V,) long: the S1/S2 row joining a keep-apart row's two fingers (−1: none); while
    # that pinch is active the row is off, since the pinch asks those fingers to meet

    def to(self, dtype=None, device=None) -> VectorSet[ArrayT]:
        def cv(x):
            if not isinstance(x, torch.Tensor):
                return x
            return x.to(dtype=dtype if x.is_floating_point() and dtype else x.dtype, device=device or x.device)

        return VectorSet(**{k: cv(v) for k, v in vars(self).items()})

    @staticmethod
    def plain_rows(D_robot: torch.Tensor) -> VectorSet[torch.Tensor]:
        """Rows between robot points only (D_robot (V, P)): no human side, no pinch groups, no keep-apart; for
        mappers that build each row's targets themselves (``Backend.solve_targets``)."""
        V = D_robot.shape[0]
        zeros = torch.zeros(V, dtype=D_robot.dtype)
        return VectorSet(
            names=tuple(f"row{v}" for v in range(V)),
            D_robot=D_robot,
            D_human=torch.zeros(V, 21, dtype=D_robot.dtype),
            R_robot_human=torch.eye(3, dtype=D_robot.dtype),
            is_s1=torch.zeros(V, dtype=torch.bool),
            is_s2=torch.zeros(V, dtype=torch.bool),
            s2_fingers=torch.zeros(V, 2, dtype=torch.long),
            factor=torch.ones(V, dtype=D_robot.dtype),
            floor=zeros,
            floor_weight=zeros.clone(),
            apart_by=torch.full((V,), -1, dtype=torch.long),
        )

    def numpy(self) -> VectorSet[np.ndarray]:
        """The same constants as numpy arrays (float64), for ``build_targets`` on numpy input."""
        arrays = {f.name: _to_numpy(getattr(self, f.name)) for f in fields(self) if f.name != "names"}
        return VectorSet(names=self.names, **arrays)


def _to_numpy(x: torch.Tensor | np.ndarray) -> np.ndarray:
    return x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x


@dataclass(frozen=True)
class Targets(Generic[ArrayT]):
    """What the solver matches, per frame: B frames, V vectors, N joints."""

    target: ArrayT  # (B, V, 3) f(d)·r̂*, robot wrist frame, metres
    weight: ArrayT  # (B, V) w(d)
    angle_weight: ArrayT  # (B, V) λ, or 0 on an active pinch vector
    direction: ArrayT  # (B, V, 3) r̂*, zero where the human vector has no length
    q_ref: ArrayT  # (B, N) the regularisation centre
    human_distance: ArrayT  # (B, V) d = ‖r*‖ (metres)
    s1_active: ArrayT  # (B, V) bool
    s2_active: ArrayT  # (B, V) bool


def sigmoid_scale(d, p: ObjectiveParams):
    """s(d) = s_min + (s_max − s_min)/(1 + e^(−k(d − c))): shrinks a closing pinch toward contact."""
    xp = np if isinstance(d, np.ndarray) else torch
    return p.s_min + (p.s_max - p.s_min) / (1.0 + xp.exp(-p.k * (d - p.c)))


def _pad(x, n: int):
    """x (B, V_t, ...) → (B, V_t + n, ...) with n zero (False) rows after it, numpy or torch like x."""
    if isinstance(x, np.ndarray):
        return np.concatenate([x, np.zeros((x.shape[0], n, *x.shape[2:]), dtype=x.dtype)], 1)
    return torch.cat([x, x.new_zeros((x.shape[0], n, *x.shape[2:]))], 1)


def build_targets(p_wrist_keypoints, vectors: VectorSet[ArrayT], params: ObjectiveParams, q_ref) -> Targets[ArrayT]:
    """p_wrist_keypoints: (B, 21, 3) human, metres, wrist frame; q_ref: (B, N). numpy or torch, with a
    VectorSet of the same kind. The human side is worked out for the target vectors only; the keep-apart
    rows, which ``_vector_set`` puts last, get their weight (or 0) and zeros elsewhere."""
    xp = np if isinstance(p_wrist_keypoints, np.ndarray) else torch
    n_apart = int((vectors.floor > 0).sum())
    V = vectors.floor.shape[0] - n_apart
    r_human = vectors.D_human[:V] @ p_wrist_keypoints  # (B, V, 3)
    r_star = r_human @ vectors.R_robot_human.T
    d = ((r_star * r_star).sum(-1)) ** 0.5
    direction = r_star / d.clip(min=1e-12)[..., None]
    s1_active = vectors.is_s1[:V] & (d <= params.epsilon)
    s2_fingers = vectors.s2_fingers[:V]
    s2_active = vectors.is_s2[:V] & s1_active[:, s2_fingers[:, 0]] & s1_active[:, s2_fingers[:, 1]]
    length = xp.where(s2_active, params.eta, xp.where(s1_active, sigmoid_scale(d, params) * d, params.beta * d))
    ones = xp.ones_like(d)  # torch.where of two Python floats would answer in float32
    weight = xp.where(s2_active, params.w_s2, xp.where(s1_active, params.w_s1, params.w_default * ones))
    # A pinch drives its vector toward zero length, where the direction means nothing and the angle's
    # curvature grows as 1/‖r‖²: the angle term is dropped on active S1/S2 vectors.
    angle_weight = xp.where(s1_active | s2_active, 0.0, params.lam * ones)
    weight, angle_weight = weight * vectors.factor[:V], angle_weight * vectors.factor[:V]
    target = direction * length[..., None]
    if n_apart:
        # keep-apart rows carry their weight (0 while the pinch between their two fingers is active)
        apart_by = vectors.apart_by[V:]
        pinching = (s1_active | s2_active)[:, apart_by.clip(0)] & (apart_by >= 0)
        apart_weight = xp.where(pinching, 0.0, vectors.floor_weight[V:] * ones[:, :1])
        weight = xp.concatenate([weight, apart_weight], 1) if xp is np else torch.cat([weight, apart_weight], 1)
        target, direction, angle_weight, d = (_pad(x, n_apart) for x in (target, direction, angle_weight, d))
        s1_active, s2_active = _pad(s1_active, n_apart), _pad(s2_active, n_apart)
    return Targets(
        target=target,
        weight=weight,
        angle_weight=angle_weight,
        direction=direction,
        q_ref=q_ref,
        human_distance=d,
        s1_active=s1_active,
        s2_active=s2_active,
    )
