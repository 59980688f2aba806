"""The link pairs of a hand that are always in contact, found by sampling postures, as MoveIt's setup
assistant finds the collisions to disable: pairs of adjacent links (joined by a joint, counting the links
rigid with either end) that touch in any posture, and pairs that touch at the zero pose or in nearly every
posture. Such a contact is the model's (meshes overlapping at a knuckle), not the motion's: a check that
counted it would call every frame colliding."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from handretarget.robot.urdf import read_urdf, read_urdf_limits, rigid_links
from handretarget.sim.hand import SimHand

SAMPLES = 200  # random postures within the limits, besides the zero pose
ALWAYS_SHARE = 0.95  # a pair touching in this share of them is always in contact


def _adjacent(urdf: Path) -> set[frozenset[str]]:
    """Pairs of links joined by a movable joint, either side widened to the links rigid with it."""
    _, links, joints = read_urdf(urdf)
    rigid = {link: rigid_links(link, joints) for link in links}
    return {frozenset((a, b)) for j in joints if j.kind != "fixed" for a in rigid[j.parent] for b in rigid[j.child]}


def always_touching(
    urdf: str | Path, joint_names: Sequence[str], held: Sequence[str] = (), samples: int = SAMPLES, seed: int = 0
) -> list[tuple[str, str]]:
    """The pairs (link_a, link_b), each sorted, in a sorted list; ConfigError where PyBullet cannot load the
    hand. Random postures from ``seed``, so the same URDF gives the same list."""
    urdf = Path(urdf)
    lower, upper = read_urdf_limits(urdf, joint_names)
    rng = np.random.default_rng(seed)
    postures = rng.uniform(lower, upper, (samples, len(joint_names)))
    adjacent = _adjacent(urdf)
    counts: dict[frozenset[str], int] = {}
    with SimHand(urdf, joint_names, held=held) as hand:
        hand.reset(np.clip(0.0, lower, upper))
        at_zero = {frozenset((c.link_a, c.link_b)) for c in hand.self_collisions()}
        for q in postures:
            hand.reset(q)
            for c in hand.self_collisions():
                key = frozenset((c.link_a, c.link_b))
                counts[key] = counts.get(key, 0) + 1
    found = at_zero | {k for k, n in counts.items() if n >= ALWAYS_SHARE * samples or k in adjacent}
    return sorted((a, b) for a, b in map(sorted, found))
