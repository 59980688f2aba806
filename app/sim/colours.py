"""Link colours for pictures of a hand: the URDF's where they tell links apart, else one colour per finger
(the palm grey-blue, each finger's distal link lighter). The renders and the browser viewer share them."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import pybullet as pb

from handretarget.errors import InvalidInput

PALM_COLOUR = (0.30, 0.34, 0.40)
# Fingers in the order of their first joint in joint_names (Allegro and LEAP: index, middle, ring, thumb)
FINGER_COLOURS = ((0.16, 0.42, 0.80), (0.17, 0.58, 0.30), (0.90, 0.55, 0.10), (0.82, 0.20, 0.24), (0.52, 0.30, 0.72))
TIP_LIGHTEN = 0.45  # the distal link: this much of the way to white
COLOUR_MODES = ("auto", "urdf", "fingers")


def finger_chains(body: int, client: int, joint_index: Sequence[int]) -> dict[int, int]:
    """Link index → finger number (0, 1, …, by the first of its joints in ``joint_index``), −1 for the palm:
    the links joined to the root by fixed joints only."""
    n = pb.getNumJoints(body, physicsClientId=client)
    infos = [pb.getJointInfo(body, j, physicsClientId=client) for j in range(n)]
    parent = {info[0]: info[16] for info in infos}
    fixed = {info[0]: info[2] == pb.JOINT_FIXED for info in infos}
    rank = {j: k for k, j in enumerate(joint_index)}
    root_of: dict[int, int] = {-1: -1}  # link → the link under the palm that starts its chain, or −1

    def chain(link: int) -> int:
        if link not in root_of:
            up = chain(parent[link])
            root_of[link] = up if up != -1 else (-1 if fixed[link] else link)
        return root_of[link]

    for link in range(n):
        chain(link)
    roots = {r for r in root_of.values() if r != -1}
    first = {r: min((rank.get(j, n + j) for j in range(n) if root_of[j] == r), default=n) for r in roots}
    order = {r: k for k, r in enumerate(sorted(roots, key=lambda r: first[r]))}
    return {link: -1 if r == -1 else order[r] for link, r in root_of.items()}


def has_own_colours(visuals) -> bool:
    """Whether the URDF's colours tell links apart: any saturated one (not black, grey or white meshes).
    ``visuals``: PyBullet's getVisualShapeData rows."""
    return any(max(v[7][:3]) - min(v[7][:3]) > 0.25 for v in visuals)


def link_colours(
    body: int, client: int, joint_index: Sequence[int], mode: Literal["auto", "urdf", "fingers"] = "auto"
) -> dict[int, tuple[float, float, float]]:
    """Link index → RGB (0–1) for every link with a visual shape: the URDF's own (``urdf``, or ``auto`` where
    they tell links apart), else painted by finger (``fingers``)."""
    if mode not in COLOUR_MODES:
        raise InvalidInput(f"colours: {mode!r} is not one of {list(COLOUR_MODES)}")
    visuals = pb.getVisualShapeData(body, physicsClientId=client)
    with_visuals = {v[1] for v in visuals}
    if mode == "urdf" or (mode == "auto" and has_own_colours(visuals)):
        return {v[1]: (float(v[7][0]), float(v[7][1]), float(v[7][2])) for v in visuals}
    finger = finger_chains(body, client, joint_index)
    children: dict[int, list[int]] = {link: [] for link in finger}
    for link in finger:
        if link >= 0:
            children[pb.getJointInfo(body, link, physicsClientId=client)[16]].append(link)

    def seen_below(link: int) -> bool:
        return any(c in with_visuals or seen_below(c) for c in children[link])

    colours: dict[int, tuple[float, float, float]] = {}
    for link in with_visuals:
        k = finger.get(link, -1)
        if k < 0:
            rgb = np.array(PALM_COLOUR)
        else:
            rgb = np.array(FINGER_COLOURS[k % len(FINGER_COLOURS)])
            if not seen_below(link):  # the last link one sees of the finger: its tip
                rgb = rgb + TIP_LIGHTEN * (1.0 - rgb)
        colours[link] = (float(rgb[0]), float(rgb[1]), float(rgb[2]))
    return colours
