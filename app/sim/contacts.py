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
    normal_velocity: float = 0.0  # m/s, the hand point's velocity relative to the other's along the normal
    friction_world: np.ndarray | None = None  # (3,) N, the solver's friction force on the hand, world frame


def point_velocity(client: int, body: int, link: int, p_world: np.ndarray) -> np.ndarray:
    """(3,) m/s world velocity of the point ``p_world`` fixed to ``body``'s ``link`` (−1: the base)."""
    if link < 0:
        p_com = np.array(pb.getBasePositionAndOrientation(body, physicsClientId=client)[0])
        v, w = (np.array(x) for x in pb.getBaseVelocity(body, physicsClientId=client))
    else:
        state = pb.getLinkState(body, link, computeLinkVelocity=1, physicsClientId=client)
        p_com, v, w = np.array(state[0]), np.array(state[6]), np.array(state[7])
    return v + np.cross(w, p_world - p_com)


def contacts_between(client: int, hand: int, other: int, link_names: dict[int, str]) -> list[Contact]:
    """Every contact point between ``hand`` and ``other``, strongest first."""
    found = []
    for pt in pb.getContactPoints(hand, other, physicsClientId=client):
        p_on_hand, p_on_other, n = np.array(pt[5]), np.array(pt[6]), np.array(pt[7])
        # PyBullet's normal is "on B, pointing towards A" (B the other body, A the hand): separating is positive
        v_rel = point_velocity(client, hand, pt[3], p_on_hand) - point_velocity(client, other, pt[4], p_on_other)
        # lateralFriction·lateralFrictionDir is the force on B; the hand (A) gets the reverse (a test holds a
        # box on a slope with it)
        friction = -(float(pt[10]) * np.array(pt[11]) + float(pt[12]) * np.array(pt[13]))
        found.append(
            Contact(
                link=link_names.get(pt[3], str(pt[3])),
                p_world=p_on_other,
                normal_world=n,
                depth=-float(pt[8]),
                normal_force=float(pt[9]),
                normal_velocity=float(v_rel @ n),
                friction_world=friction,
            )
        )
    return sorted(found, key=lambda c: -c.normal_force)
