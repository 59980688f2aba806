"""URDF → ``KinematicModel``: the joint tree flattened into levels.

The URDF's joints are read here with the standard library in float64: pytorch-kinematics (used by the tests
as the reference FK) parses origins in float32, whose rotations are orthonormal only to ~6e-8 and would put
an error of that size into the analytic Jacobian.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from handretarget.errors import ConfigError
from handretarget.robot.kinematics import KinematicModel

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str  # revolute, continuous, prismatic, fixed, ...
    parent: str
    child: str
    T_parent_joint: torch.Tensor  # (4, 4) float64
    axis: torch.Tensor  # (3,) float64
    lower: float
    upper: float
    mimic: str | None = None  # the joint this one follows (<mimic joint=...>), if any
    multiplier: float = 1.0  # a mimic joint's value: multiplier·(the followed joint) + offset
    offset: float = 0.0
    velocity: float = 0.0  # <limit velocity>, rad/s or m/s; 0 where the URDF gives none

    @property
    def movable(self) -> bool:
        return self.kind in ("revolute", "continuous", "prismatic")


def _attrib(e: ET.Element, tag: str, key: str) -> str:
    """The ``key`` of ``e``'s ``<tag>``; KeyError naming both where the element or the attribute is missing."""
    found = e.find(tag)
    if found is None or key not in found.attrib:
        raise KeyError(f"<{e.tag} name={e.get('name')!r}> has no <{tag} {key}=...>")
    return found.attrib[key]


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split()) if text else default


def rpy_xyz_matrix(rpy: Sequence[float], xyz: Sequence[float]) -> torch.Tensor:
    """URDF origin → T (4, 4): R = Rz(yaw)·Ry(pitch)·Rx(roll), float64."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T = torch.eye(4, dtype=torch.float64)
    T[:3, :3] = torch.tensor(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ],
        dtype=torch.float64,
    )
    T[:3, 3] = torch.tensor(xyz, dtype=torch.float64)
    return T


def read_urdf(urdf: str | Path) -> tuple[str, list[str], list[UrdfJoint]]:
    """(root link, all link names, joints) of a URDF file."""
    path = Path(urdf)
    if not path.is_file():
        raise ConfigError(f"urdf: no such file {str(path)!r}")
    try:
        robot = ET.parse(path).getroot()
        links = [e.attrib["name"] for e in robot.findall("link")]
        joints = []
        for e in robot.findall("joint"):
            origin = e.find("origin")
            attrs = origin.attrib if origin is not None else {}
            axis_e, limit_e = e.find("axis"), e.find("limit")
            limit = limit_e.attrib if limit_e is not None else {}
            kind = e.attrib["type"]
            unbounded = kind == "continuous"
            mimic = e.find("mimic")
            mimic_attrs = mimic.attrib if mimic is not None else {}
            joints.append(
                UrdfJoint(
                    name=e.attrib["name"],
                    kind=kind,
                    parent=_attrib(e, "parent", "link"),
                    child=_attrib(e, "child", "link"),
                    T_parent_joint=rpy_xyz_matrix(
                        _floats(attrs.get("rpy"), (0.0, 0.0, 0.0)), _floats(attrs.get("xyz"), (0.0, 0.0, 0.0))
                    ),
                    axis=torch.tensor(
                        _floats(axis_e.attrib.get("xyz") if axis_e is not None else None, (1.0, 0.0, 0.0)),
                        dtype=torch.float64,
                    ),
                    lower=-math.pi if unbounded else float(limit.get("lower", 0.0)),
                    upper=math.pi if unbounded else float(limit.get("upper", 0.0)),
                    mimic=mimic_attrs["joint"] if mimic is not None else None,
                    multiplier=float(mimic_attrs.get("multiplier", 1.0)),
                    offset=float(mimic_attrs.get("offset", 0.0)),
                    velocity=float(limit.get("velocity", 0.0)),
                )
            )
    except (ET.ParseError, KeyError, AttributeError, ValueError) as exc:
        raise ConfigError(f"urdf {str(path)!r} could not be read: {exc!r}") from exc
    by_name = {j.name: j for j in joints}
    for j in joints:
        if j.mimic is not None and (j.mimic not in by_name or not by_name[j.mimic].movable):
            raise ConfigError(f"urdf {str(path)!r}: joint {j.name!r} mimics {j.mimic!r}, which is not a movable joint")
        if j.mimic is not None and not (math.isfinite(j.multiplier) and math.isfinite(j.offset)):
            raise ConfigError(f"urdf {str(path)!r}: joint {j.name!r}: mimic multiplier and offset must be finite")
    children = {j.child for j in joints}
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise ConfigError(f"urdf {str(path)!r}: expected one root link, found {roots}")
    return roots[0], links, joints


@dataclass(frozen=True)
class Coupling:
    """A mimic joint resolved to the actuated joint at the end of its chain of mimics: value = mult·q + offset."""

    joint: str
    driver: str
    mult: float
    offset: float


def mimic_couplings(
    joints: Sequence[UrdfJoint], joint_names: Sequence[str], held: Sequence[str] = ()
) -> list[Coupling]:
    """The mimic joints (not held) that follow, directly or through other mimics, a joint of ``joint_names``,
    in URDF order. ConfigError on a cycle of mimics."""
    by_name = {j.name: j for j in joints}
    out = []
    for j in joints:
        if j.mimic is None or not j.movable or j.name in held or j.name in joint_names:
            continue
        mult, offset, seen, at = 1.0, 0.0, {j.name}, j
        while at.mimic is not None and at.name not in joint_names:
            mult, offset = mult * at.multiplier, mult * at.offset + offset
            at = by_name[at.mimic]
            if at.name in seen:
                raise ConfigError(f"mimic joints {sorted(seen)} follow each other in a cycle")
            seen.add(at.name)
        if at.name in joint_names:
            out.append(Coupling(j.name, at.name, mult, offset))
    return out


def full_joint_values(couplings: Sequence[Coupling], joint_names: Sequence[str], q: np.ndarray):
    """(names, values (..., N + M)): the actuated joints then every coupled mimic joint, for what sets the whole
    hand (the PyBullet check, renders, viewers)."""
    q = np.asarray(q, dtype=np.float64)
    col = {n: i for i, n in enumerate(joint_names)}
    extra = [c.mult * q[..., col[c.driver]] + c.offset for c in couplings]
    values = np.concatenate([q, np.stack(extra, -1)], -1) if extra else q
    return [*joint_names, *(c.joint for c in couplings)], values


def _skew(a: torch.Tensor) -> torch.Tensor:
    x, y, z = a.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack([torch.stack([o, -z, y], -1), torch.stack([z, o, -x], -1), torch.stack([-y, x, o], -1)], -2)


def _point(name: str) -> tuple[str, torch.Tensor]:
    """A point name → (its link, its homogeneous position in the link frame): ``link`` is the link frame's
    origin, ``link@x,y,z`` the point at (x, y, z) m in that frame (e.g. the middle of a phalanx)."""
    link, _, offset = name.partition("@")
    if not offset:
        return link, torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=torch.float64)
    try:
        xyz = [float(x) for x in offset.split(",")]
    except ValueError:
        xyz = []
    if len(xyz) != 3 or not all(math.isfinite(x) for x in xyz):
        raise ConfigError(f"point {name!r}: expected link@x,y,z with three finite numbers (metres)")
    return link, torch.tensor([*xyz, 1.0], dtype=torch.float64)


def load_kinematic_model(
    urdf: str | Path,
    joint_names: Sequence[str],
    wrist_link: str,
    link_names: Sequence[str],
    held: Sequence[str] = (),
) -> KinematicModel:
    """Build the model computing ``link_names`` in the ``wrist_link`` frame, with qpos in ``joint_names`` order.

    Mimic joints that follow a listed joint (and are not ``held``) move with it; other movable joints the
    config does not list are held at zero (``handretarget.robot.urdf.check_movable_joints`` refuses a config that
    leaves one out unsaid). The wrist link must be rigidly attached to the URDF root, so its frame is a
    constant. The listed joints' limits are narrowed where a follower would leave its own.
    """
    root, _, joints = read_urdf(urdf)
    coupled = {c.joint: c for c in mimic_couplings(joints, joint_names, held)}
    by_parent: dict[str, list[UrdfJoint]] = {}
    for j in joints:
        by_parent.setdefault(j.parent, []).append(j)
    movable: dict[str, UrdfJoint] = {}
    links: dict[str, tuple[str | None, torch.Tensor]] = {}  # link name → (anchor movable joint or None, T_anchor_link)
    tree: list[tuple[str, str | None, torch.Tensor, torch.Tensor, str]] = []  # movable joints: (name, parent
    # anchor, T_anchor_joint, axis, kind)

    def walk(link: str, anchor: str | None, T_anchor_link: torch.Tensor) -> None:
        links[link] = (anchor, T_anchor_link)
        for joint in by_parent.get(link, []):
            T_anchor_joint = T_anchor_link @ joint.T_parent_joint
            if joint.kind != "fixed" and (joint.name in joint_names or joint.name in coupled):
                movable[joint.name] = joint
                kind = "prismatic" if joint.kind == "prismatic" else "revolute"
                tree.append((joint.name, anchor, T_anchor_joint, joint.axis, kind))
                walk(joint.child, joint.name, torch.eye(4, dtype=torch.float64))
            else:
                if joint.kind != "fixed":
                    log.debug("joint %s is not in the config's joint_names: held at 0", joint.name)
                walk(joint.child, anchor, T_anchor_joint)

    walk(root, None, torch.eye(4, dtype=torch.float64))

    missing = [j for j in joint_names if j not in movable or movable[j].mimic is not None]
    if missing:
        known = [j.name for j in joints if j.movable and j.mimic is None]
        raise ConfigError(f"joint_names: {missing} are not movable joints of {urdf} to drive (a mimic joint follows "
                          f"the joint it mimics); it has {known}")  # fmt: skip
    for name in [wrist_link, *link_names]:
        if _point(name)[0] not in links:
            raise ConfigError(f"link {name!r} is not in {urdf}; links: {sorted(links)}")
    anchor, T_root_wrist = links[wrist_link]
    if anchor is not None:
        raise ConfigError(f"wrist_link {wrist_link!r} moves with joint {anchor!r}; it must be fixed to the root")

    depth: dict[str | None, int] = {None: 0}
    for name, parent, *_ in tree:  # walk() visits parents before children
        depth[name] = depth[parent] + 1
    order = sorted(tree, key=lambda t: depth[t[0]])  # stable: keeps URDF order within a level
    frame_index: dict[str | None, int] = {None: 0, **{t[0]: i + 1 for i, t in enumerate(order)}}
    qcol = {j: i for i, j in enumerate(joint_names)}

    levels, previous, first = [], [0], 0  # previous: frame indices of the last level (root for level 1)
    for d in range(1, max(depth.values()) + 1):
        parents = [frame_index[t[1]] for t in order if depth[t[0]] == d]
        # parents that are the previous level in order (or all the root) need no gather
        contiguous = parents == previous or set(parents) == {0} == set(previous)
        levels.append((first, first + len(parents), None if contiguous else torch.tensor(parents)))
        previous = list(range(first + 1, first + len(parents) + 1))
        first += len(parents)

    axis = torch.stack([t[3] / t[3].norm() for t in order])
    prismatic = torch.tensor([t[4] == "prismatic" for t in order])
    K = torch.zeros(len(order), 4, 4, dtype=torch.float64)
    K[:, :3, :3] = _skew(axis) * (~prismatic)[:, None, None]
    Pz = torch.zeros_like(K)
    Pz[:, :3, 3] = axis * prismatic[:, None]

    ancestors: dict[str | None, set[str]] = {None: set()}
    for name, parent, *_ in order:
        ancestors[name] = ancestors[parent] | {name}
    point_frame, p_frame_point, ancestor = [], [], []
    for name in link_names:
        link, p_link_point = _point(name)
        anchor, T_anchor_link = links[link]
        point_frame.append(frame_index[anchor])
        p_frame_point.append(T_anchor_link @ p_link_point)
        ancestor.append([1.0 if t[0] in ancestors[anchor] else 0.0 for t in order])

    lower, upper = _coupled_limits(movable, joint_names, coupled.values())
    driver = {t[0]: coupled[t[0]] if t[0] in coupled else Coupling(t[0], t[0], 1.0, 0.0) for t in order}
    slot_q = torch.tensor([qcol[driver[t[0]].driver] for t in order])
    slot_mult = torch.tensor([driver[t[0]].mult for t in order], dtype=torch.float64)
    slot_map = torch.zeros(len(order), len(joint_names), dtype=torch.float64)
    slot_map[torch.arange(len(order)), slot_q] = slot_mult
    slot_of = {t[0]: i for i, t in enumerate(order)}
    kind = {t[0]: t[4] for t in order}
    return KinematicModel(
        joint_names=tuple(joint_names),
        lower=lower,
        upper=upper,
        link_names=tuple(link_names),
        slot_names=tuple(t[0] for t in order),
        slot_q=slot_q,
        slot_mult=slot_mult,
        slot_offset=torch.tensor([driver[t[0]].offset for t in order], dtype=torch.float64),
        q_slot=torch.tensor([slot_of[j] for j in joint_names]),
        slot_map=slot_map,
        T_wrist_root=torch.linalg.inv(T_root_wrist),
        T_parent_joint=torch.stack([t[2] for t in order]),
        K=K,
        K2=K @ K,
        Pz=Pz,
        axis=axis,
        levels=tuple(levels),
        point_frame=torch.tensor(point_frame),
        p_frame_point=torch.stack(p_frame_point),
        ancestor=torch.tensor(ancestor, dtype=torch.float64),
        upstream=torch.tensor(
            [[1.0 if a[0] in ancestors[b[0]] and kind[a[0]] != "prismatic" else 0.0 for b in order] for a in order],
            dtype=torch.float64,
        ),
        prismatic=prismatic,
        any_prismatic=bool(prismatic.any()),
        any_mimic=bool(coupled),
    )


def _coupled_limits(movable: dict[str, UrdfJoint], joint_names: Sequence[str], couplings) -> tuple:
    """(lower, upper) (N,) of the listed joints, each narrowed so that every mimic following it stays within its
    own URDF limits; ConfigError where nothing is left."""
    lower = torch.tensor([movable[j].lower for j in joint_names], dtype=torch.float64)
    upper = torch.tensor([movable[j].upper for j in joint_names], dtype=torch.float64)
    col = {j: i for i, j in enumerate(joint_names)}
    for c in couplings:
        f = movable[c.joint]
        if c.mult == 0.0:
            continue
        a, b = sorted(((f.lower - c.offset) / c.mult, (f.upper - c.offset) / c.mult))
        i = col[c.driver]
        lower[i], upper[i] = max(lower[i].item(), a), min(upper[i].item(), b)
        if lower[i] > upper[i]:
            raise ConfigError(f"mimic joint {c.joint!r} ({c.mult:g}·{c.driver} + {c.offset:g}): no value of "
                              f"{c.driver} keeps both joints within their limits")  # fmt: skip
    return lower, upper


def _mesh_candidates(urdf: Path, filename: str) -> list[Path]:
    """Where a mesh reference may point: relative to the URDF; ``package://PKG/REST`` as REST beside the URDF or
    under a PKG folder beside it or above it; ``file://`` and absolute paths as they are."""
    if filename.startswith("file://"):
        return [Path(filename[len("file://"):])]
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://"):].partition("/")
        return [urdf.parent / rest, *(d / package / rest for d in (urdf.parent, *urdf.parent.parents))]
    return [Path(filename) if Path(filename).is_absolute() else urdf.parent / filename]


def rigid_links(link: str, joints: Sequence[UrdfJoint]) -> list[str]:
    """``link`` and every link joined to it by fixed joints alone, up and down (one rigid body), ``link`` first
    and the others in the order they are reached."""
    found, frontier = [link], [link]
    while frontier:
        at = frontier.pop()
        for j in joints:
            if j.kind == "fixed" and at in (j.parent, j.child):
                other = j.child if j.parent == at else j.parent
                if other not in found:
                    found.append(other)
                    frontier.append(other)
    return found


def resolve_mesh(urdf: str | Path, filename: str) -> Path | None:
    """The file a mesh reference of ``urdf`` names (the first of ``_mesh_candidates`` that exists), or None."""
    return next((c for c in _mesh_candidates(Path(urdf), filename) if c.is_file()), None)


def missing_meshes(urdf: str | Path) -> list[str]:
    """The mesh references of a URDF that resolve to no file (``_mesh_candidates``), in order, once each."""
    path = Path(urdf)
    names = dict.fromkeys(e.attrib.get("filename", "") for e in ET.parse(path).getroot().iter("mesh"))
    return [n for n in names if resolve_mesh(path, n) is None]


def links_without_inertial(urdf: str | Path) -> list[str]:
    """Links other than the root (every joint's child) with no ``<inertial>``: PyBullet gives each 1 kg, which a
    fingertip frame of no mass at all, hanging off a finger, cannot be."""
    robot = ET.parse(Path(urdf)).getroot()
    children = {_attrib(e, "child", "link") for e in robot.findall("joint")}
    links = robot.findall("link")
    return [e.attrib["name"] for e in links if e.find("inertial") is None and e.attrib["name"] in children]


def check_movable_joints(urdf: str | Path, joint_names: Sequence[str], held: Sequence[str] = ()) -> None:
    """ConfigError unless every movable joint of the URDF is in ``joint_names``, a mimic following one of them,
    or ``held`` (kept at 0, said so on purpose), naming the ones that are not."""
    _, _, joints = read_urdf(urdf)
    movable = {j.name: j for j in joints if j.movable}
    listed = set(joint_names)
    problems = []
    listed_mimics = [n for n in joint_names if n in movable and movable[n].mimic is not None]
    if listed_mimics:
        problems.append(
            f"joint_names: {listed_mimics} are mimic joints (they follow "
            f"{[movable[n].mimic for n in listed_mimics]}): leave them out, they move with the joint they follow"
        )
    coupled = {c.joint for c in mimic_couplings(joints, joint_names, held)}
    orphans = [n for n, j in movable.items() if j.mimic is not None and n not in coupled and n not in held
               and n not in listed]  # fmt: skip
    if orphans:
        problems.append(f"mimic joints {orphans} follow no joint of joint_names: list what they follow, or hold them")
    free = [n for n, j in movable.items() if n not in listed and n not in held and j.mimic is None]
    if free:
        problems.append(f"movable joints {free} are neither in joint_names nor held: (held joints stay at 0)")
    not_movable = [n for n in held if n not in movable]
    if not_movable:
        problems.append(f"held: {not_movable} are not movable joints of the URDF")
    both = [n for n in held if n in listed]
    if both:
        problems.append(f"held: {both} are also in joint_names")
    if problems:
        raise ConfigError(f"{urdf}: " + "; ".join(problems))


def read_urdf_limits(urdf: str | Path, joint_names: Sequence[str]):
    """(lower (N,), upper (N,)) numpy, rad or m, for the named joints of a URDF."""
    _, _, joints = read_urdf(urdf)
    by_name = {j.name: j for j in joints}
    missing = [j for j in joint_names if j not in by_name]
    if missing:
        raise ConfigError(f"joint_names: {missing} are not joints of {urdf}")
    return (
        np.array([by_name[j].lower for j in joint_names], dtype=np.float64),
        np.array([by_name[j].upper for j in joint_names], dtype=np.float64),
    )


def read_urdf_velocities(urdf: str | Path, joint_names: Sequence[str]) -> np.ndarray:
    """(N,) numpy: each named joint's ``<limit velocity>`` (rad/s or m/s), 0 where the URDF gives none."""
    _, _, joints = read_urdf(urdf)
    by_name = {j.name: j for j in joints}
    missing = [j for j in joint_names if j not in by_name]
    if missing:
        raise ConfigError(f"joint_names: {missing} are not joints of {urdf}")
    return np.array([by_name[j].velocity for j in joint_names], dtype=np.float64)
