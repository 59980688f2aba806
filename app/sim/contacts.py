"""Contacts between the hand and another body, as PyBullet reports them after a step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb


@dataclass(frozen=True)
class Contact:
    link: str  # the hand's link
    p_world: np.ndarray  # (3,) m, the contact point on the other body
    normal_world: np.ndarray  # (3,) unit, from the other body toward the hand
    depth: float  # m of penetration (positive) or separation within the solver's margin (negative)
    normal_force: float  # N, what the constraint solver applied along the normal in the last step


def contacts_between(client: int, hand: int, other: int, link_names: dict[int, str]) -> list[Contact]:
    """Every contact point between ``hand`` and ``other``, strongest first."""
    found = [
        Contact(
            link=link_names.get(pt[3], str(pt[3])),
            p_world=np.array(pt[6]),
            normal_world=np.array(pt[7]),
            depth=-float(pt[8]),
            normal_force=float(pt[9]),
        )
        for pt in pb.getContactPoints(hand, other, physicsClientId=client)
    ]
    return sorted(found, key=lambda c: -c.normal_force)

