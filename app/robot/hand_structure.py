"""What a robot hand is, read from its URDF alone: init-config writes a config from it, check-config holds a
config against it.

- The palm: the first rigid body (links joined by fixed joints) below the root from which two or more movable
  joints leave. The movable joints passed on the way down (a wrist, a forearm) are ``held``: the hand is
  retargeted in the palm's frame, which they would only move.
- The fingers: one per last movable joint below the palm — the links below it, ending at its leaf farthest
  from the finger's base — counting driven and mimic joints alike, so a finger of one driven joint and its
  mimic followers is a finger. A finger's own joints are those of its path no other finger shares.
- The thumb: the one finger whose joints or links are named "thumb", if one is; else the finger whose base → tip
  direction at the zero pose agrees least with the others' (on a two-finger hand that is a guess, said in
  ``guesses``). The others are named by their order across the palm from the thumb's side (index, middle,
  ring, little); a gap between neighbours of 1.75 times the narrowest or more is a missing finger there.
- Knuckles: a finger's joint locations at the zero pose, joints within ``MERGE_M`` of each other (an abduction
  axis and a flexion axis) counted as one. Where a finger has three or more, its last two stand for the
  human PIP and DIP (the thumb's MCP and IP); with two, the last is the PIP (the thumb's MCP).
- The wrist frame: z along the non-thumb fingers' mean direction, y across their row of bases toward the
  thumb (away from it on a left hand), x = y × z; the hand's length: wrist → middle tip at its straightest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from handretarget.errors import ConfigError
from handretarget.human.hand_model import FINGERS as HUMAN_FINGERS
from handretarget.human.hand_model import HandShape
from handretarget.robot.kinematics import forward_points
from handretarget.robot.urdf import UrdfJoint, load_kinematic_model, read_urdf, rigid_links

HUMAN_HAND_LENGTH_M = HandShape().hand_length  # the parametric hand's wrist → middle tip, straight: β's denominator
MERGE_M = 0.005  # joints closer than this at the zero pose sit at one knuckle
GAP_RATIO = 1.75  # a gap between neighbouring finger bases this many times the narrowest leaves a finger out
WRIST_BEHIND_M = 0.02  # a rigid link this far behind the finger bases is at the wrist (the LEAP's root)
LENGTH_SAMPLES = 256  # postures sampled for the hand's straightest wrist → middle tip


@dataclass(frozen=True)
class RobotFinger:
    tip: str  # the finger's end: its leaf farthest from its base
    joints: tuple[str, ...]  # its own movable joints, palm → tip, mimic joints included
    knuckles: tuple[str, ...]  # one link per joint location, palm → tip: the child of its last joint there
    human: str | None = None  # the human finger that drives it; None: more fingers than the human hand has

    @property
    def base(self) -> str:
        return self.knuckles[0]

    @property
    def middle_points(self) -> tuple[str | None, str | None]:
        """(the human PIP's point, the DIP's) — the thumb's MCP and IP — or None where the finger has none; never
        the tip (a URDF whose finger ends at its last joint's link)."""
        k = [link for link in self.knuckles if link != self.tip]
        if len(k) >= 3:
            return k[-2], k[-1]
        return (k[-1], None) if len(k) == 2 else (None, None)


@dataclass(frozen=True)
class HandStructure:
    urdf: Path
    root: str
    palm: str
    wrist_link: str
    joint_names: tuple[str, ...]  # the driven joints: movable, neither mimic nor held, in URDF order
    held: tuple[str, ...]  # the movable joints between the root and the palm
    fingers: tuple[RobotFinger, ...]  # the thumb first, then across the palm from its side
    R_wrist_human: np.ndarray  # (3, 3) columns: the human wrist axes in the wrist link's frame
    hand_length_m: float  # wrist → middle tip (or the middle of the non-thumb fingers), at its straightest
    p_wrist_links: dict[str, np.ndarray]  # every link's origin (3,) at the zero pose, wrist frame
    guesses: tuple[str, ...] = ()  # what was read with little to go on, a sentence each

    def finger(self, human: str) -> RobotFinger | None:
        return next((f for f in self.fingers if f.human == human), None)

    @property
    def unmapped_humans(self) -> list[str]:
        """The human fingers no robot finger follows."""
        return [h for h in HUMAN_FINGERS if self.finger(h) is None]

    @property
    def unplaced(self) -> list[RobotFinger]:
        """Robot fingers no human finger drives (beyond the human hand's five)."""
        return [f for f in self.fingers if f.human is None]


def _palm_body(urdf: Path, root: str, joints: list[UrdfJoint]) -> tuple[list[str], list[UrdfJoint], list[str]]:
    """(the palm body's links, the movable joints leaving it, the movable joints held on the way down)."""
    body = rigid_links(root, joints)
    held: list[str] = []
    while True:
        out = [j for j in joints if j.movable and j.parent in body]
        if len(out) >= 2:
            return body, out, held
        if not out:
            raise ConfigError(f"{urdf}: no body below the root has two or more movable joints leaving it: no palm "
                              "with fingers to find")  # fmt: skip
        held.append(out[0].name)
        body = rigid_links(out[0].child, joints)


def _palm_link(body: list[str], out: list[UrdfJoint], joints: list[UrdfJoint]) -> str:
    """The body's deepest link above every joint leaving it."""
    parent = {j.child: j.parent for j in joints}

    def up(link: str) -> list[str]:
        path = [link]
        while path[-1] in parent and parent[path[-1]] in body:
            path.append(parent[path[-1]])
        return path[::-1]

    paths = [up(j.parent) for j in out]
    palm = paths[0][0]
    for links_at in zip(*paths, strict=False):
        if len(set(links_at)) != 1:
            break
        palm = links_at[0]
    return palm


def _finger_paths(out: list[UrdfJoint], joints: list[UrdfJoint]) -> dict[str, tuple[list[UrdfJoint], list[str]]]:
    """{last movable joint: (its path's movable joints from the palm, the leaves below it)} below the palm."""
    by_parent: dict[str, list[UrdfJoint]] = {}
    for j in joints:
        by_parent.setdefault(j.parent, []).append(j)
    found: dict[str, tuple[list[UrdfJoint], list[str]]] = {}

    def walk(link: str, path: list[UrdfJoint]) -> None:
        below = by_parent.get(link, [])
        if not below:
            last = path[-1]
            found.setdefault(last.name, (path, []))[1].append(link)
        for j in below:
            walk(j.child, [*path, j] if j.movable else path)

    for j in out:
        walk(j.child, [j])
    # a leaf off a finger's middle (a sensor frame) ends at a joint on another finger's path: not a finger
    inner = {j.name for path, _ in found.values() for j in path[:-1]}
    return {last: v for last, v in found.items() if last not in inner}


def _zero_pose(urdf: Path, joint_names, frame: str, links: list[str], held) -> tuple[np.ndarray, object]:
    """(the links' origins (L, 3) in ``frame`` at q = 0 clipped into the limits, the kinematic model)."""
    model = load_kinematic_model(urdf, joint_names, frame, links, held)
    q0 = torch.as_tensor(np.clip(0.0, model.lower.numpy(), model.upper.numpy()))[None]
    return forward_points(model, q0, jacobian=False)[0][0].numpy(), model


def _knuckles(path: list[UrdfJoint], own: set[str], p: dict[str, np.ndarray]) -> tuple[str, ...]:
    """One link per location of the finger's own joints, palm → tip (see the module docstring)."""
    knuckles: list[str] = []
    for j in path:
        if j.name not in own:
            continue
        if knuckles and np.linalg.norm(p[j.child] - p[knuckles[-1]]) < MERGE_M:
            knuckles[-1] = j.child
        else:
            knuckles.append(j.child)
    return tuple(knuckles)


def _thumb(fingers: list[RobotFinger], directions: np.ndarray) -> tuple[int, str | None]:
    """(the thumb's row, or a sentence where it is a guess): the one finger named so, else the direction (F, 3)
    unit agreeing least with the others (the opposing one)."""
    named = [i for i, f in enumerate(fingers) if any("thumb" in x.lower() for x in (*f.joints, *f.knuckles, f.tip))]
    if len(named) == 1:
        return named[0], None
    n = len(directions)
    agreement = [np.mean([directions[i] @ directions[k] for k in range(n) if k != i]) for i in range(n)]
    thumb = int(np.argmin(agreement))
    guess = None
    if n == 2:
        guess = (f"the thumb is the finger ending at {fingers[thumb].tip!r} by the URDF's order: two fingers oppose "
                 "each other alike (name a link or joint of the thumb's 'thumb' to say which)")  # fmt: skip
    return thumb, guess


def _names_across(side: np.ndarray) -> list[int]:
    """side (F,): each non-thumb finger's base across the palm, increasing away from the thumb → its slot from
    the index (0) outward, leaving a slot out at each wide gap while the slots fit the human hand."""
    order = np.argsort(side)
    gaps = np.diff(side[order])
    slots = [0]
    narrowest = gaps.min() if len(gaps) else 0.0
    for g in gaps:
        skip = int(round(g / narrowest)) - 1 if narrowest > 1e-6 and g >= GAP_RATIO * narrowest else 0
        slots.append(slots[-1] + 1 + skip)
    if slots[-1] > len(HUMAN_FINGERS) - 2:
        slots = list(range(len(order)))  # the gaps do not fit four fingers: plain order
    by_finger = [0] * len(order)
    for slot, i in zip(slots, order, strict=True):
        by_finger[i] = slot
    return by_finger


def read_hand(urdf: str | Path, hand: str = "right") -> HandStructure:
    """The structure of the hand in ``urdf`` (see the module docstring); ConfigError where it has no palm with
    two fingers."""
    urdf = Path(urdf).resolve()
    if hand not in ("right", "left"):
        raise ConfigError(f"hand: {hand!r} is not one of ['right', 'left']")
    root, links, joints = read_urdf(urdf)
    body, out, held_path = _palm_body(urdf, root, joints)
    palm = _palm_link(body, out, joints)
    held = tuple(held_path)
    joint_names = tuple(j.name for j in joints if j.movable and j.mimic is None and j.name not in held)
    paths = _finger_paths(out, joints)
    if len(paths) < 2:
        raise ConfigError(f"{urdf}: found {len(paths)} finger below the palm {palm!r}; a hand has two or more")
    p0, _ = _zero_pose(urdf, joint_names, palm, links, held)
    p_palm = dict(zip(links, p0, strict=True))
    uses: dict[str, int] = {}
    for path, _ in paths.values():
        for j in path:
            uses[j.name] = uses.get(j.name, 0) + 1
    fingers = []
    for path, leaves in paths.values():
        own = {j.name for j in path if uses[j.name] == 1}
        knuckles = _knuckles(path, own, p_palm)
        tip = max(leaves, key=lambda leaf: np.linalg.norm(p_palm[leaf] - p_palm[knuckles[0]]))
        fingers.append(RobotFinger(tip=tip, joints=tuple(j.name for j in path if j.name in own), knuckles=knuckles))

    direction = np.array([p_palm[f.tip] - p_palm[f.base] for f in fingers])
    length = np.linalg.norm(direction, axis=1)
    for f, d in zip(fingers, length, strict=True):
        if not d > 1e-3:
            raise ConfigError(f"{urdf}: the finger ending at {f.tip!r} has no link beyond its first joint "
                              f"({f.joints[0]!r}): its tip is where that joint is; give it a fixed tip link at the "
                              "fingertip (<joint type='fixed'> to a link named like 'index_tip')")  # fmt: skip
    direction /= length[:, None]
    thumb, guess = _thumb(fingers, direction)
    others = [i for i in range(len(fingers)) if i != thumb]
    z_palm = direction[others].mean(0)
    z_palm /= np.linalg.norm(z_palm)
    wrist = _wrist_link(body, [f.base for f in fingers], p_palm, z_palm)

    p0, model = _zero_pose(urdf, joint_names, wrist, links, held)
    p = dict(zip(links, p0, strict=True))
    tips, base = (np.array([p[getattr(f, a)] for f in fingers]) for a in ("tip", "base"))
    z = (tips - base)[others]
    z = (z / np.linalg.norm(z, axis=1, keepdims=True)).mean(0)
    z /= np.linalg.norm(z)
    centre = base[others].mean(0)
    spread = base[others] - centre
    spread -= np.outer(spread @ z, z)
    y = np.linalg.svd(spread)[2][0] if len(others) > 1 else base[thumb] - centre
    y = y - (y @ z) * z
    y /= np.linalg.norm(y)
    y *= np.sign((tips[thumb] - centre) @ y) * (1.0 if hand == "right" else -1.0)
    R = np.stack([np.cross(y, z), y, z], 1)
    sign = 1.0 if hand == "right" else -1.0
    toward_thumb = {i: sign * float((base[i] - centre) @ y) for i in others}
    slots = _names_across(-np.array([toward_thumb[i] for i in others]))
    named = {thumb: "thumb"} | {i: HUMAN_FINGERS[1 + s] if s < 4 else None for i, s in zip(others, slots, strict=True)}
    order = [thumb, *sorted(others, key=lambda i: -toward_thumb[i])]
    fingers = [RobotFinger(fingers[i].tip, fingers[i].joints, fingers[i].knuckles, named[i]) for i in order]
    middle = next((f for f in fingers if f.human == "middle"), fingers[1 + (len(fingers) - 1) // 2])
    if not np.isfinite(R).all():
        raise ConfigError(f"{urdf}: the fingers' directions at the zero pose give no wrist frame (they are "
                          "parallel to the row of their bases); set R_robot_human_rpy by hand")  # fmt: skip
    return HandStructure(
        urdf=urdf, root=root, palm=palm, wrist_link=wrist, joint_names=joint_names, held=held,
        fingers=tuple(fingers), R_wrist_human=R, hand_length_m=_straightest(model, links.index(middle.tip)),
        p_wrist_links=p, guesses=(guess,) if guess else (),
    )  # fmt: skip


def _wrist_link(body: list[str], bases: list[str], p_palm: dict[str, np.ndarray], z: np.ndarray) -> str:
    """A palm-body link named like a wrist, if there is one; else the palm-body link farthest behind the finger
    bases against the fingers' direction ``z`` when that is over ``WRIST_BEHIND_M`` (the LEAP's root sits at
    the wrist, its palm link at the knuckles); else the first of the body's links there (the root's side)."""
    named = next((link for link in body if "wrist" in link.lower()), None)
    if named is not None:
        return named
    bases_z = np.mean([p_palm[b] @ z for b in bases])
    behind = np.array([bases_z - p_palm[link] @ z for link in body])
    k = int(np.argmax(behind))
    if behind[k] > WRIST_BEHIND_M:
        return body[k]
    return body[0]


def _straightest(model, tip: int) -> float:
    """The largest distance (m) from the model's frame to link ``tip`` over the zero pose and sampled postures:
    a finger that cannot straighten fully (a mimic offset) is as long as it can reach."""
    lower, upper = model.lower.numpy(), model.upper.numpy()
    rng = np.random.default_rng(0)
    q = np.concatenate([np.clip(0.0, lower, upper)[None], rng.uniform(lower, upper, (LENGTH_SAMPLES, len(lower)))])
    p = forward_points(model, torch.as_tensor(q), jacobian=False)[0].numpy()
    return float(np.linalg.norm(p[:, tip], axis=1).max())
