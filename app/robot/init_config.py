"""A first vector config for a robot hand from its URDF alone (``handretarget init-config``), meant to work as
it is written; the user edits from there.

The hand's structure (palm, held wrist joints, fingers, thumb, names, knuckles, wrist frame) comes from
``handretarget.robot.hand_structure``. From it: ``R_robot_human_rpy`` (the wrist frame), β (the wrist → middle tip at
its straightest over the parametric hand's 0.18 m), and per finger the vectors wrist→tip, →PIP and →DIP (the
thumb's MCP and IP) where the finger has those points, finger→thumb (s1) and finger→finger (s2); keep-apart
groups of those points between neighbouring fingers and between the thumb and the fingers past the index, at
0.8 of the narrowest spacing of the finger bases; the link pairs always in contact (given: the command samples
them with ``handretarget.sim.touching``), which the check and the keep-apart rows leave out. Every other setting is the
code's default, which is meant to be good on any hand.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from handretarget.errors import ConfigError
from handretarget.robot.hand_structure import HUMAN_HAND_LENGTH_M, HandStructure, read_hand
from handretarget.robot.urdf import read_urdf_limits

log = logging.getLogger(__name__)

KEEP_APART_SPACING = 0.8  # keep-apart distance over the narrowest spacing of neighbouring finger bases
MID_NAMES = {"thumb": ("thumb_mcp", "thumb_ip")}  # the human points a finger's two middle points follow


@dataclass
class GeneratedConfig:
    """The config (a mapping, as YAML holds it), a comment for some of its top-level keys, the structure it was
    made from, and what the user should know (each a sentence)."""

    config: dict
    structure: HandStructure
    comments: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) → (roll, pitch, yaw), the URDF convention; at a pitch of ±90° (gimbal
    lock) the roll is 0 and the yaw carries the turn."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's note on gimbal lock, which it resolves
        roll, pitch, yaw = Rotation.from_matrix(R).as_euler("xyz")
    return float(roll), float(pitch), float(yaw)


def _vectors(hand: HandStructure) -> list[dict]:
    wrist, vectors = hand.wrist_link, []
    mapped = [f for f in hand.fingers if f.human is not None]
    for f in mapped:
        vectors.append({"name": f"wrist_{f.human}", "links": [wrist, f.tip], "human": ["wrist", f"{f.human}_tip"]})
    for finger, f in ((f.human, f) for f in mapped if f.human is not None):
        names = MID_NAMES.get(finger, (f"{finger}_pip", f"{finger}_dip"))
        for link, human in zip(f.middle_points, names, strict=True):
            if link is not None:
                vectors.append({"name": f"wrist_{human}", "links": [wrist, link], "human": ["wrist", human]})
    thumb = hand.finger("thumb")
    others = [f for f in mapped if f.human != "thumb"]
    if thumb is not None:
        for f in others:
            vectors.append({"name": f"{f.human}_thumb", "links": [f.tip, thumb.tip],
                            "human": [f"{f.human}_tip", "thumb_tip"], "group": "s1"})  # fmt: skip
        for k, f in enumerate(others):
            for g in others[k + 1 :]:
                vectors.append({"name": f"{f.human}_{g.human}", "links": [f.tip, g.tip],
                                "human": [f"{f.human}_tip", f"{g.human}_tip"], "group": "s2"})  # fmt: skip
    return vectors


def _keep_apart(hand: HandStructure) -> dict | None:
    """Groups of each finger's points and pairs of neighbouring fingers (and the thumb with the fingers past the
    index), at 0.8 of the narrowest spacing of the finger bases; None where there are no such pairs or the
    bases coincide. Rows between links always in contact are dropped by the loader."""
    mapped = [f for f in hand.fingers if f.human is not None]
    points = {f.human: [p for p in (*f.middle_points, f.tip) if p is not None] for f in mapped}
    others = [f.human for f in mapped if f.human != "thumb"]
    pairs = [[a, b] for a, b in zip(others, others[1:], strict=False)]
    if "thumb" in points:
        pairs += [["thumb", f] for f in others[1:]]
    if not pairs:
        return None
    p = hand.p_wrist_links
    bases = [p[f.base] for f in mapped if f.human != "thumb"]
    spacing = min(float(np.linalg.norm(a - b)) for a, b in zip(bases, bases[1:], strict=False))
    if round(KEEP_APART_SPACING * spacing, 4) <= 0:
        return None
    return {"distance": round(KEEP_APART_SPACING * spacing, 4), "points": points, "pairs": pairs}


def _q_rest(hand: HandStructure) -> np.ndarray:
    """A relaxed start: each joint a fifth of the way from 0 toward its larger limit (0 where 0 is the middle)."""
    lower, upper = read_urdf_limits(hand.urdf, hand.joint_names)
    bad = [n for n, lo, hi in zip(hand.joint_names, lower, upper, strict=True) if not np.isfinite([lo, hi]).all()]
    if bad:
        raise ConfigError(f"{hand.urdf}: joints {bad} have no finite limits; give each <limit lower= upper=>")
    toward = np.where(np.abs(upper) >= np.abs(lower), upper, lower) * (np.abs(upper + lower) > 0.1)
    return np.clip(0.2 * toward, lower, upper)


def init_config(
    urdf: str | Path, hand: str = "right", name: str | None = None, touching: Sequence[tuple[str, str]] = ()
) -> GeneratedConfig:
    """The config for ``urdf``; ``touching``: the link pairs always in contact (``handretarget.sim.touching``, which
    the command samples in PyBullet), written as ``sim.ignore_collisions``."""
    structure = read_hand(urdf, hand)
    urdf = structure.urdf
    q_rest = _q_rest(structure)
    out = GeneratedConfig(config={}, structure=structure, warnings=list(structure.guesses))
    pairs = [tuple(p) for p in touching]
    beta = round(structure.hand_length_m / HUMAN_HAND_LENGTH_M, 3)
    config: dict[str, Any] = {
        "name": name or urdf.stem,
        "urdf": str(urdf),
        "hand": hand,
        "wrist_link": structure.wrist_link,
        "joint_names": list(structure.joint_names),
    }
    if structure.held:
        config["held"] = list(structure.held)
        out.comments["held"] = ("movable joints between the root and the palm (a wrist, a forearm): held at 0, the "
                                "hand is retargeted in the palm's frame")  # fmt: skip
    config |= {
        "R_robot_human_rpy": [round(v, 6) + 0.0 for v in _rpy(structure.R_wrist_human)],  # + 0.0: no -0.0
        "q_rest": [round(float(v), 4) for v in q_rest],
        "objective": {"beta": beta, "s_max": beta},
        "vectors": _vectors(structure),
    }
    out.comments["objective"] = (f"beta: the wrist → middle tip at its straightest, "
                                 f"{structure.hand_length_m:.3f} m, over the parametric hand's "
                                 f"{HUMAN_HAND_LENGTH_M} m")  # fmt: skip
    keep_apart = _keep_apart(structure)
    if keep_apart is not None:
        config["keep_apart"] = keep_apart
    if pairs:
        config["sim"] = {"ignore_collisions": [list(p) for p in pairs]}
        out.comments["sim"] = ("link pairs in contact at the zero pose or in nearly every sampled posture "
                               "(adjacent links, overlapping meshes): the check and the keep-apart rows leave them "
                               "out")  # fmt: skip
    out.config = config
    for f in structure.unplaced:
        out.warnings.append(f"the finger ending at {f.tip!r} has no human finger to follow (the human hand has five)")
    for human in structure.unmapped_humans:
        out.warnings.append(f"no robot finger follows the human {human}")
    return out
