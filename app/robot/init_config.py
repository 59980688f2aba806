"""A first vector config for a robot hand from its URDF alone (``handretarget init-config``): the user edits
from there.

From the zero pose: the finger chains are the root→leaf paths below the palm (the deepest link above every
leaf) with two or more movable joints, each ending at its leaf; the thumb is the chain whose base→tip
direction agrees least with the others'. The wrist frame: z along the other fingers' mean direction, y along
the row of their bases toward the thumb (away from it for a left hand), x = y × z (the palm side);
``R_robot_human_rpy`` maps it, and the human fingers are the robot's others in their order from the thumb
(index, middle, ring, little). β is the robot's wrist→middle-tip length over the parametric hand's (0.18 m).
Vectors: wrist→tip, →PIP and →DIP per finger (PIP and DIP: the child links of a chain's last two movable
joints; the thumb's MCP and IP), finger→thumb (s1), finger→finger (s2); keep-apart groups of those points
between neighbouring fingers and between the thumb and the fingers past the index. The wrist point is the
wrist link's origin: where a URDF has no link at the wrist, that is the palm's, and β and the wrist vectors
want a look.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch

from app.errors import ConfigError
from app.robot.kinematics import forward_points
from app.robot.urdf import load_kinematic_model, read_urdf

HUMAN_HAND_LENGTH_M = 0.18  # the parametric hand's wrist → middle tip, straight
FINGER_NAMES = ("index", "middle", "ring", "little")
KEEP_APART_M = 0.036  # the Allegro configs' distance; a hand with thinner fingers wants less


def _chains(urdf: Path, root: str, links: list[str], joints: list) -> tuple[str, dict[str, list]]:
    """(palm link, {leaf link: its movable joints root → leaf}) for chains of two or more movable joints."""
    parent_joint = {j.child: j for j in joints}
    children = {j.parent for j in joints}
    chains = {}
    for leaf in (link for link in links if link not in children):
        path, link = [], leaf
        while link in parent_joint:
            path.append(parent_joint[link])
            link = parent_joint[link].parent
        movable = [j for j in reversed(path) if j.movable and j.mimic is None]
        if len(movable) >= 2:
            chains[leaf] = (list(reversed(path)), movable)
    if len(chains) < 2:
        raise ConfigError(f"{urdf}: found {len(chains)} finger chain(s) (leaves below two or more movable joints)")
    ancestry = [[root] + [j.child for j in path] for path, _ in chains.values()]
    palm = root
    for links_at in zip(*ancestry, strict=False):
        if len(set(links_at)) != 1:
            break
        palm = links_at[0]
    return palm, {leaf: movable for leaf, (_, movable) in chains.items()}


def _rigid_links(joints: list, palm: str) -> list[str]:
    """The palm and every link joined to it by fixed joints alone, up toward the root and down."""
    found, frontier = [palm], [palm]
    while frontier:
        link = frontier.pop()
        for j in joints:
            if j.kind != "fixed":
                continue
            other = j.child if j.parent == link else j.parent if j.child == link else None
            if other is not None and other not in found:
                found.append(other)
                frontier.append(other)
    return found


def _zero_pose(urdf: Path, joint_names: list[str], frame: str, links: list[str]):
    """(the links' origins (L, 3) in ``frame`` at q = 0 (clipped into the limits), the model)."""
    model = load_kinematic_model(urdf, joint_names, frame, links)
    q0 = torch.as_tensor(np.clip(0.0, model.lower.numpy(), model.upper.numpy()))[None]
    return forward_points(model, q0, jacobian=False)[0][0].numpy(), model


def _wrist_link(urdf: Path, joints: list, joint_names: list[str], palm: str, bases: list[str], z: np.ndarray):
    """A link rigid with the palm and named like a wrist, if the URDF has one; else the rigid link farthest back
    from the finger bases against the fingers' direction ``z`` (in the palm frame) when that is over 2 cm —
    the LEAP's root sits at the wrist, its palm link at the knuckles; else the palm."""
    rigid = _rigid_links(joints, palm)
    named = next((link for link in rigid if "wrist" in link.lower()), None)
    if named is not None:
        return named
    p, _ = _zero_pose(urdf, joint_names, palm, [*rigid, *bases])
    behind = (p[len(rigid) :] @ z).mean() - p[: len(rigid)] @ z
    k = int(np.argmax(behind))
    return rigid[k] if behind[k] > 0.02 else palm


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) → (roll, pitch, yaw), the URDF convention."""
    pitch = math.asin(-max(-1.0, min(1.0, R[2, 0])))
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _thumb_and_direction(p: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """p: n tips then n chain bases (2n, 3) → (the chain opposing the others: the thumb, the others' mean
    direction base → tip (3,), unit)."""
    direction = p[:n] - p[n:]
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    agreement = [np.mean([direction[i] @ direction[k] for k in range(n) if k != i]) for i in range(n)]
    thumb = int(np.argmin(agreement))
    z = direction[[i for i in range(n) if i != thumb]].mean(0)
    return thumb, z / np.linalg.norm(z)


def init_config(urdf: str | Path, hand: str = "right", name: str | None = None) -> dict:
    """The config (a mapping, as YAML holds it) for ``urdf``."""
    urdf = Path(urdf).resolve()
    if hand not in ("right", "left"):
        raise ConfigError(f"hand: {hand!r} is not one of ['right', 'left']")
    root, links, joints = read_urdf(urdf)
    palm, chains = _chains(urdf, root, links, joints)
    joint_names = [j.name for j in joints if j.movable and j.mimic is None]  # mimic joints follow theirs
    leaves = list(chains)
    bases = [chains[leaf][0].child for leaf in leaves]
    _, z_palm = _thumb_and_direction(_zero_pose(urdf, joint_names, palm, [*leaves, *bases])[0], len(leaves))
    wrist = _wrist_link(urdf, joints, joint_names, palm, bases, z_palm)
    p, model = _zero_pose(urdf, joint_names, wrist, [*leaves, *bases])
    tips, base = p[: len(leaves)], p[len(leaves) :]
    thumb, z = _thumb_and_direction(p, len(leaves))
    others = [i for i in range(len(leaves)) if i != thumb]
    # y: along the row of the other fingers' bases (their main direction across z), signed toward the thumb's tip
    spread = base[others] - base[others].mean(0)
    spread -= np.outer(spread @ z, z)
    y = np.linalg.svd(spread)[2][0] if len(others) > 1 else base[thumb] - base[others].mean(0)
    y -= (y @ z) * z
    y /= np.linalg.norm(y)
    y *= np.sign((tips[thumb] - base[others].mean(0)) @ y) * (1.0 if hand == "right" else -1.0)
    R = np.stack([np.cross(y, z), y, z], 1)  # columns: the human wrist axes in the robot wrist frame
    side = {i: (base[i] - base[others].mean(0)) @ R[:, 1] * (1.0 if hand == "right" else -1.0) for i in others}
    order = sorted(others, key=lambda i: -side[i])  # from the thumb's side outward
    if len(order) > len(FINGER_NAMES):
        raise ConfigError(f"{urdf}: {len(order)} fingers besides the thumb; the human hand has {len(FINGER_NAMES)}")
    fingers = {"thumb": thumb, **{FINGER_NAMES[k]: i for k, i in enumerate(order)}}
    middle = fingers.get("middle", order[len(order) // 2])
    beta = float(np.linalg.norm(tips[middle])) / HUMAN_HAND_LENGTH_M

    def points(i: int) -> tuple[str, str, str]:
        """(the PIP point, the DIP point, the tip) of chain i: child links of its last two movable joints."""
        movable = chains[leaves[i]]
        return movable[-2].child, movable[-1].child, leaves[i]

    mid_names = {"thumb": ("thumb_mcp", "thumb_ip")}
    vectors = []
    for finger, i in fingers.items():
        pip, dip, tip = points(i)
        a, b = mid_names.get(finger, (f"{finger}_pip", f"{finger}_dip"))
        vectors += [{"name": f"wrist_{finger}", "links": [wrist, tip], "human": ["wrist", f"{finger}_tip"]},
                    {"name": f"wrist_{a}", "links": [wrist, pip], "human": ["wrist", a]},
                    {"name": f"wrist_{b}", "links": [wrist, dip], "human": ["wrist", b]}]  # fmt: skip
    names = [f for f in fingers if f != "thumb"]
    for f in names:
        vectors.append({"name": f"{f}_thumb", "links": [points(fingers[f])[2], points(thumb)[2]],
                        "human": [f"{f}_tip", "thumb_tip"], "group": "s1"})  # fmt: skip
    for k, f in enumerate(names):
        for g in names[k + 1 :]:
            vectors.append({"name": f"{f}_{g}", "links": [points(fingers[f])[2], points(fingers[g])[2]],
                            "human": [f"{f}_tip", f"{g}_tip"], "group": "s2"})  # fmt: skip
    pairs = [[a, b] for a, b in zip(names, names[1:], strict=False)] + [["thumb", f] for f in names[1:]]
    lower, upper = model.lower.numpy(), model.upper.numpy()
    # a relaxed start: each joint a fifth of the way from 0 toward its larger limit (0 where 0 is the middle)
    toward = np.where(np.abs(upper) >= np.abs(lower), upper, lower) * (np.abs(upper + lower) > 0.1)
    rest = np.clip(0.2 * toward, lower, upper)
    config = {
        "name": name or urdf.stem,
        "urdf": str(urdf),
        "hand": hand,
        "wrist_link": wrist,
        "joint_names": joint_names,
        "R_robot_human_rpy": [round(v, 6) for v in _rpy(R)],
        "q_rest": [round(float(v), 4) for v in rest],
        "objective": {"beta": round(beta, 3), "s_max": round(beta, 3)},
        "vectors": vectors,
        "keep_apart": {
            "distance": KEEP_APART_M,
            "points": {f: list(points(i)) for f, i in fingers.items()},
            "pairs": pairs,
        },
    }
    return config
