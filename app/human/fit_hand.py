"""Keypoints → the parametric hand's 20 joint angles, for mappers that need joint angles from a keypoint
input (a camera): each digit's angles from the directions of its three bones, in closed form.

In a digit's base frame (``HumanHandModel.R_wrist_base``) the model's bones are Rx(−a)·(sin θ_k, 0, cos θ_k),
a the abduction and θ_k the summed flexions up to bone k. So the abduction is the turn about x that brings the
bones into the x–z plane — for measured bones that are not quite coplanar, the one that minimises their
squared y-components (weighted by nothing: directions only, so the operator's size and bone lengths do not
matter) — and each θ_k is the bone's angle in that plane. On the model's own keypoints it is exact, for any
abduction within ±90° and any flexion; where a digit's bones all lie along its flexion direction (an MCP at
90° with the finger otherwise straight) the abduction cannot be seen and is taken as 0.
"""

from __future__ import annotations

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.hand_model import HumanHandModel

_MIRROR = np.array([1.0, -1.0, 1.0])
_CHAINS = np.array([[1, 2, 3, 4], [5, 6, 7, 8], [9, 10, 11, 12], [13, 14, 15, 16], [17, 18, 19, 20]])
_MODEL = HumanHandModel()
UNOBSERVABLE = 1e-2  # Σ over a digit's bones of their squared off-flexion-axis components


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2.0 * np.pi) - np.pi


def fit_joint_angles(p_wrist_keypoints: np.ndarray, side: str = "right") -> np.ndarray:
    """(T, 21, 3) keypoints in the human wrist frame of ``side`` → (T, 20) rad, JOINT_NAMES order."""
    if side not in ("right", "left"):
        raise InvalidInput(f"side: {side!r} is not one of ['right', 'left']")
    p = np.asarray(p_wrist_keypoints, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (21, 3):
        raise InvalidInput(f"keypoints: expected (T, 21, 3), got {p.shape}")
    p = p * _MIRROR if side == "left" else p  # the model's left is the mirror
    joints = p[:, _CHAINS]  # (T, 5, 4, 3)
    bones = np.diff(joints, axis=2)  # (T, 5, 3, 3)
    u = bones / np.maximum(np.linalg.norm(bones, axis=-1, keepdims=True), 1e-12)
    v = np.einsum("fji,tfkj->tfki", _MODEL.R_wrist_base, u)  # R_baseᵀ·u, (T, 5, 3, 3)
    y, z = v[..., 1], v[..., 2]
    syy, szz, syz = (y * y).sum(-1), (z * z).sum(-1), (y * z).sum(-1)
    # minimises Σ (cos a·y − sin a·z)² in (−90°, 90°], which holds every abduction; its twin a ± 180° fits the
    # points as well with every flexion mirrored (a finger bent backward), so it is never taken
    a = 0.5 * np.arctan2(2.0 * syz, szz - syy)
    # bones along the flexion direction (the palm normal) leave the abduction unobservable: 0 there
    a = np.where(syy + szz < UNOBSERVABLE, 0.0, a)
    c, s = np.cos(a)[..., None], np.sin(a)[..., None]
    x_in, z_in = v[..., 0], s * y + c * z  # each bone in the finger's plane
    theta = np.arctan2(x_in, z_in)  # (T, 5, 3): summed flexion up to each bone
    flex = np.concatenate([theta[..., :1], _wrap(np.diff(theta, axis=-1))], -1)
    return np.concatenate([a[..., None], flex], -1).reshape(len(p), 20)
