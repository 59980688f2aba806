"""Estimate the human wrist frame from keypoints, so the result ignores where the whole hand is.

Wrist frame (both hands): origin at the wrist keypoint; z toward the middle MCP; x the normal of the plane
through the wrist, index and middle MCPs, pointing out of the palm (the side the fingers curl toward); y = z × x.
That plane is dex-retargeting's, so a hand read here is in the frame of the shared recording the Allegro configs
were tuned on (the recording read again comes back unrotated; docs/benchmarks.md). For a right hand y points to
the index side, for a left hand to the little-finger side (a mirror image cannot be rotated onto a right hand).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.keypoints import INDEX_MCP, MIDDLE_MCP, WRIST, as_keypoints, image_to_metric
from handretarget.human.state import HandState


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b for (T, 3) arrays; at T = 1 np.cross spends most of its time on axis bookkeeping."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt((v * v).sum(-1))


def estimate_R_world_wrist(p_world: np.ndarray, hand: Literal["right", "left"]) -> np.ndarray:
    """p_world: (T, 21, 3) any right-handed frame → R_world_wrist (T, 3, 3), columns = wrist axes."""
    z = p_world[:, MIDDLE_MCP] - p_world[:, WRIST]
    across = p_world[:, INDEX_MCP] - p_world[:, MIDDLE_MCP]  # middle → index
    x = _cross(across, z)
    if hand == "left":
        x = -x
    nz, na, nx = _norm(z), _norm(across), _norm(x)
    bad = (nz < 1e-9) | (na < 1e-9) | (nx < 1e-6 * na * nz)  # sin(angle) < 1e-6: no plane
    if bad.any():
        raise InvalidInput(
            f"keypoints: frame {int(np.argmax(bad))} is degenerate: wrist and the index and middle MCPs "
            "do not span a palm plane"
        )
    z = z / nz[:, None]
    x = x - (x * z).sum(-1, keepdims=True) * z
    x = x / _norm(x)[:, None]
    y = _cross(z, x)
    return np.stack([x, y, z], axis=-1)


def to_wrist_frame(p_world: np.ndarray, hand: Literal["right", "left"]) -> np.ndarray:
    """p_world (T, 21, 3) → p_wrist (T, 21, 3): the same points in the estimated wrist frame."""
    R_world_wrist = estimate_R_world_wrist(p_world, hand)
    return (p_world - p_world[:, WRIST : WRIST + 1]) @ R_world_wrist  # rows: p_k·R = (Rᵀ p_k)ᵀ


def read_hand(
    keypoints, hand: Literal["right", "left"], *, frame: str = "world", landmarks: str = "world", image_size=None
) -> tuple[np.ndarray, bool]:
    """Any accepted hand input → (p_wrist (T, 21, 3) float64 metres in the human wrist frame, ``single``):
    validated, image landmarks made metric, world keypoints turned into the estimated wrist frame."""
    p, single = as_keypoints(keypoints)
    if landmarks == "image":
        if image_size is None:
            raise InvalidInput("image_size: required with image landmarks (normalised x, y)")
        p = image_to_metric(p, image_size)
    elif landmarks != "world":
        raise InvalidInput(f"landmarks: {landmarks!r} is not one of ['world', 'image']")
    if frame == "world":
        p = to_wrist_frame(p, hand)
    elif frame != "wrist":
        raise InvalidInput(f"frame: {frame!r} is not one of ['world', 'wrist']")
    return p, single


def read_hand_state(
    keypoints, hand: Literal["right", "left"], *, frame: str = "world", landmarks: str = "world", image_size=None
) -> HandState:
    """Keypoints (21, 3) or (T, 21, 3) in any accepted form → the HandState of a keypoint input."""
    p, single = read_hand(keypoints, hand, frame=frame, landmarks=landmarks, image_size=image_size)
    return HandState(hand, p_wrist_keypoints=p, single=single)
