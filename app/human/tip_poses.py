"""The auxiliary frame {B3} and the fingertip poses in it: what the Cartesian and hybrid mappers follow.

{B3} is the middle finger's base frame (at its MCP), in the exoskeleton's finger convention
(``handretarget.human.exoskeleton.finger``): x along the straight finger, y its flexion axis, z the back of the hand.
A fingertip frame {EE} has the same convention at the tip: x along the distal phalanx, y its flexion axis,
z its nail side. {B3} is fixed to the palm, so fingertip poses in it carry the fingers' motion alone — not the
wrist's, nor where a camera or an exoskeleton sits.

Every input reaches the same frames: the exoskeleton measures the tracked tips and knows {B3} from its
calibration (``handretarget.human.exoskeleton.reconstruct``); a camera or a glove gets them from the parametric hand
(``tip_poses``): the tip positions are the keypoints, the orientations the distal phalanx of the hand model
at the joint angles (fitted to keypoints for a camera, ``handretarget.human.fit_hand``).
"""

from __future__ import annotations

import numpy as np

from handretarget.human.hand_model import TIP_KEYPOINTS, HandShape, HumanHandModel

# The hand model's frames (x toward the palm, z along the bone) → the finger convention (x along the bone, y the
# same axis, z the back of the hand): R_finger = R_model @ MODEL_TO_FINGER.
MODEL_TO_FINGER = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
MIDDLE_MCP = 9  # the keypoint at {B3}'s origin
_MIRROR = np.array([1.0, -1.0, 1.0])
_MODELS = {side: HumanHandModel(HandShape(side=side)) for side in ("right", "left")}


def R_wrist_aux(side: str) -> np.ndarray:
    """(3, 3) {B3}'s axes in the human wrist frame of ``side`` (the hand model's middle base at abduction 0)."""
    R = _MODELS["right"].R_wrist_base[2]
    if side == "left":  # conjugated by the mirror, as the model's left-hand tip frames are
        R = _MIRROR[:, None] * R * _MIRROR
    return R @ MODEL_TO_FINGER


def pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(..., 3, 3), (..., 3) → (..., 4, 4)."""
    T = np.zeros((*R.shape[:-2], 4, 4))
    T[..., :3, :3], T[..., :3, 3], T[..., 3, 3] = R, p, 1.0
    return T


def tip_poses(p_wrist_keypoints: np.ndarray, joint_angles: np.ndarray, side: str) -> np.ndarray:
    """Keypoints (T, 21, 3) in the human wrist frame and the parametric hand's joint angles (T, 20) → the five
    fingertip poses in {B3} (T, 5, 4, 4): positions from the keypoints, orientations from the hand model's
    distal phalanges at those angles."""
    R_wrist_tip = _MODELS[side].tip_rotations(joint_angles) @ MODEL_TO_FINGER  # (T, 5, 3, 3)
    R_aux_wrist = R_wrist_aux(side).T
    p_aux_tip = (p_wrist_keypoints[:, TIP_KEYPOINTS] - p_wrist_keypoints[:, None, MIDDLE_MCP]) @ R_aux_wrist.T
    return pose(R_aux_wrist @ R_wrist_tip, p_aux_tip)
