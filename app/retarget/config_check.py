"""What a new vector config gets wrong, found before it is used (``handretarget check-config``).

The config is read as the loader reads it but without refusing a movable joint nobody drives, so every
finding shows at once: frames that disagree (each finger's zero-pose wrist→tip direction against where
``R_robot_human_rpy`` puts the flat human hand's), links without ``<inertial>``, movable joints neither in
``joint_names`` nor held, tip points short of their chain's end, mesh files that are not there, names the
URDF lacks. Each finding says what to do. Mimic joints that follow a driven or held joint are reported as
such, not as findings.
"""

from __future__ import annotations

import difflib
import logging
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import torch
from pydantic import ValidationError
from scipy.spatial.transform import Rotation

from handretarget.config import read_config
from handretarget.errors import ConfigError
from handretarget.human.hand_model import FINGERS, TIP_KEYPOINTS, HandShape, HumanHandModel, pose_sequence
from handretarget.human.keypoints import KEYPOINT_NAMES
from handretarget.retarget.vector import FRAME_WARN_DEG, Retargeter
from handretarget.retarget.vector_config import VectorConfig
from handretarget.robot.hand_structure import HUMAN_HAND_LENGTH_M, HandStructure, read_hand
from handretarget.robot.kinematics import KinematicModel, forward_points
from handretarget.robot.urdf import (
    check_movable_joints,
    links_without_inertial,
    load_kinematic_model,
    mimic_couplings,
    missing_meshes,
    read_urdf,
    rpy_xyz_matrix,
)
from handretarget.sim.loadable_urdf import mesh_problems

TIP_SLACK_M = 0.005  # a fingertip point this much nearer the wrist than its chain's end is not at the tip
FIST_FRAMES = 8  # open hand → fist, streamed as a session would


@dataclass(frozen=True)
class Finding:
    kind: str  # frames, inertial, joints, tips, meshes, links, fist
    message: str
    fix: str


@dataclass(frozen=True)
class Skeleton:
    """The robot's links as drawn: every link origin (and every ``link@x,y,z`` point the config names) by
    forward kinematics, and the joint edges between link origins."""

    model: KinematicModel  # its joint order: the config's joint_names that are driven joints of the URDF
    points: tuple[str, ...]  # model.link_names
    edges: tuple[tuple[int, int], ...]  # (parent link, child link) rows of points
    tips: dict[str, str]  # robot point → the human fingertip it follows (thumb_tip, ...)

    def p_wrist_points(self, q: np.ndarray) -> np.ndarray:
        """q (N,) rad, model joint order → (P, 3) m, wrist_link frame."""
        q_batch = torch.as_tensor(np.asarray(q, dtype=np.float64))[None]
        return forward_points(self.model, q_batch, jacobian=False)[0][0].numpy()

    def q_zero(self) -> np.ndarray:
        """(N,) the zero pose, clipped into the limits: where the frames and tips are compared."""
        return np.clip(0.0, self.model.lower.numpy(), self.model.upper.numpy())


@dataclass
class ConfigReport:
    config: VectorConfig
    skeleton: Skeleton
    findings: list[Finding] = field(default_factory=list)
    frames: dict = field(default_factory=dict)
    joints: dict = field(default_factory=dict)
    fingers: dict = field(default_factory=dict)
    tips: dict = field(default_factory=dict)
    beta: dict = field(default_factory=dict)
    links_without_inertial: list[str] = field(default_factory=list)
    missing_meshes: list[str] = field(default_factory=list)
    unreadable_meshes: list[str] = field(default_factory=list)
    load_error: str | None = None  # what the ordinary loader says of this config; None: it loads

    def summary(self) -> dict:
        """The findings as JSON-ready values."""
        return {
            "config": self.config.name,
            "urdf": str(self.config.urdf),
            "loads": self.load_error is None,
            "load_error": self.load_error,
            "warnings": [vars(f) for f in self.findings],
            "frames": self.frames,
            "joints": self.joints,
            "fingers": self.fingers,
            "tips": self.tips,
            "beta": self.beta,
            "links_without_inertial": self.links_without_inertial,
            "missing_meshes": self.missing_meshes,
            "unreadable_meshes": self.unreadable_meshes,
        }


def read_vector_config(name_or_path: str | os.PathLike) -> VectorConfig:
    """A vector config as ``load_mapper_config`` reads it, less its refusal of unaccounted movable joints
    (a finding here); ConfigError on anything else."""
    path, raw = read_config(name_or_path)
    kind = raw.get("mapper", "vector")
    if kind != "vector":
        raise ConfigError(f"{path}: mapper: {kind!r}; check-config checks 'vector' configs")
    try:
        config = VectorConfig.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
    if config.urdf.suffix != ".urdf" or not config.urdf.is_file():
        raise ConfigError(f"{path}: urdf: no such URDF file {str(config.urdf)!r}")
    return config


def _near(name: str, known) -> str:
    close = difflib.get_close_matches(name, list(known), n=3)
    return f" (close: {close})" if close else ""


def _named_points(config: VectorConfig) -> list[str]:
    """Every robot point the vectors and keep-apart pairs name (``link`` or ``link@x,y,z``), in their order."""
    return [*(x for v in config.vectors for x in v.links), *(x for s in config.keep_apart for x in s.links)]


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    c = a @ b / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-12)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _joints(config: VectorConfig, joints: list, found: list[Finding]) -> tuple[list[str], dict]:
    """Sort the URDF's movable joints into driven, held, following and unused: (the joint_names to drive, the
    report's ``joints``)."""
    movable = {j.name: j for j in joints if j.movable}
    listed, held = set(config.joint_names), set(config.held)
    unknown = [n for n in config.joint_names if n not in movable]
    if unknown:
        found.append(Finding("joints", f"joint_names: {unknown} are not movable joints of the URDF",
                             f"rename or remove them; its movable joints are {list(movable)}"))  # fmt: skip
    mimics = [n for n in config.joint_names if n in movable and movable[n].mimic is not None]
    if mimics:
        found.append(Finding("joints", f"joint_names: {mimics} are mimic joints (they follow "
                             f"{[movable[n].mimic for n in mimics]})", "leave them out: they move with the joint "
                             "they follow"))  # fmt: skip
    driven = [n for n in config.joint_names if n in movable and n not in mimics]
    couplings = mimic_couplings(joints, driven, config.held)
    coupled = {c.joint for c in couplings}
    orphans = [n for n, j in movable.items() if j.mimic is not None and n not in coupled | held | listed]
    if orphans:
        found.append(Finding("joints", f"mimic joints {orphans} follow no joint of joint_names (they stand at 0)",
                             f"add the joints they follow ({[movable[n].mimic for n in orphans]}) to joint_names, "
                             "or list them under held:"))  # fmt: skip
    unused = [n for n, j in movable.items() if n not in listed and n not in held and j.mimic is None]
    if unused:
        found.append(Finding(
            "joints", f"movable joints {unused} are neither in joint_names nor held: (the retargeter holds them at "
            "0; loading this config for retarget, serve or check refuses it)",
            "add each to joint_names (in the qpos order you want) to drive it, or list it under held: to keep it "
            "at 0 on purpose",
        ))  # fmt: skip
    bad_held = [n for n in config.held if n not in movable]
    if bad_held:
        found.append(Finding("joints", f"held: {bad_held} are not movable joints of the URDF",
                             f"remove them; its movable joints are {list(movable)}"))  # fmt: skip
    both = [n for n in config.held if n in listed]
    if both:
        found.append(Finding("joints", f"held: {both} are also in joint_names", "keep each in one of the two"))
    return driven, {
        "driven": driven,
        "held": [n for n in config.held if n in movable],
        "follow": {c.joint: f"follows {c.driver} ×{c.mult:g} + {c.offset:g}" for c in couplings},
        "unused": unused,
    }


def _skeleton(config: VectorConfig, links: list[str], joints: list, joint_names: list[str]) -> Skeleton:
    """The drawing's model; ConfigError only where nothing can be drawn (the wrist link is missing or moves)."""
    extra = [p for p in dict.fromkeys(_named_points(config)) if "@" in p and p.partition("@")[0] in links]
    tips: dict[str, str] = {}
    for v in config.vectors:
        for link, h in zip(v.links, v.human, strict=True):
            if h in TIP_KEYPOINTS and link.partition("@")[0] in links:
                tips.setdefault(link, KEYPOINT_NAMES[h])
    names = [*links, *extra]
    model = load_kinematic_model(config.urdf, joint_names, config.wrist_link, names, config.held)
    row = {link: i for i, link in enumerate(links)}
    edges = tuple((row[j.parent], row[j.child]) for j in joints if j.parent in row and j.child in row)
    return Skeleton(model=model, points=tuple(names), edges=edges, tips=tips)


def _frames(report: ConfigReport, P: dict[str, np.ndarray]) -> None:
    """Each finger's zero-pose wrist→tip vector against the flat human hand's, as R_robot_human_rpy maps it;
    and the direction across the fingers (index tip − the outermost finger's tip), which the finger
    directions alone cannot tell from a turn about the fingers."""
    config = report.config
    R = rpy_xyz_matrix(config.R_robot_human_rpy, (0.0, 0.0, 0.0))[:3, :3].numpy()
    p_human = HumanHandModel(HandShape(side=config.hand)).keypoints(np.zeros(20))
    robot: dict[str, np.ndarray] = {}
    human: dict[str, np.ndarray] = {}
    for v in config.vectors:
        if v.human[0] == 0 and v.human[1] in TIP_KEYPOINTS and all(x in P for x in v.links):
            finger = FINGERS[TIP_KEYPOINTS.index(v.human[1])]
            robot.setdefault(finger, P[v.links[1]] - P[v.links[0]])
            human.setdefault(finger, p_human[v.human[1]])
    angles = {f: round(_angle_deg(robot[f], R @ human[f]), 1) for f in FINGERS if f in robot}
    fingers = [f for f in FINGERS[1:] if f in robot]
    report.frames = {"angles_deg": angles, "across_deg": None, "R_robot_human_rpy": list(config.R_robot_human_rpy)}
    if not fingers:
        report.findings.append(Finding("frames", "no wrist→fingertip vector (human [wrist, index_tip] etc.): the "
                                       "frames cannot be compared", "add one per finger"))  # fmt: skip
        return
    pairs_r = [robot[f] for f in fingers]
    pairs_h = [human[f] for f in fingers]
    if len(fingers) > 1:
        a, b = fingers[0], fingers[-1]
        report.frames["across_deg"] = round(_angle_deg(robot[a] - robot[b], R @ (human[a] - human[b])), 1)
        pairs_r.append(robot[a] - robot[b])
        pairs_h.append(human[a] - human[b])
    off = {f: angles[f] for f in fingers if angles[f] > FRAME_WARN_DEG}
    across = report.frames["across_deg"]
    if off or (across is not None and across > FRAME_WARN_DEG):
        r = np.array([x / np.linalg.norm(x) for x in pairs_r])
        h = np.array([x / np.linalg.norm(x) for x in pairs_h])
        suggested = None
        if len(r) > 1:
            fit = Rotation.align_vectors(r, h)[0].as_euler("xyz")  # R = Rz·Ry·Rx, the URDF's rpy
            suggested = [round(float(x), 3) for x in fit]
        report.frames["suggested_R_robot_human_rpy"] = suggested
        fits = f"; these fingers fit {suggested}" if suggested else ""
        shown = ", ".join(f"{f} {a:.0f}°" for f, a in angles.items())
        rpy = [round(v, 4) for v in config.R_robot_human_rpy]
        report.findings.append(Finding(
            "frames", f"at the zero pose the fingers point away from the human wrist frame as R_robot_human_rpy "
            f"{rpy} maps it ({shown}; across the fingers {across}°; more than {FRAME_WARN_DEG:.0f}° is wrong, the "
            "thumb is not judged): the solver still converges, to a wrong posture",
            f"check wrist_link and set R_robot_human_rpy: its columns are the human x (out of the palm), y (toward "
            f"the thumb), z (along the fingers) in the {config.wrist_link} frame{fits} (docs/configs.md)",
        ))  # fmt: skip


def _chain(link: str, joints: list) -> tuple[set[str], set[str]]:
    """(the links above ``link`` that move with its finger, itself included; every link below it)."""
    parent = {j.child: j for j in joints}
    up, x = [], link
    while x in parent:
        up.append(x)
        x = parent[x].parent
    moving = {link} | {a for k, a in enumerate(up) if any(parent[b].movable for b in up[k:])}
    below, frontier = set(), [link]
    while frontier:
        x = frontier.pop()
        children = [j.child for j in joints if j.parent == x]
        below.update(children)
        frontier += children
    return moving, below


def _tips(report: ConfigReport, joints: list, P: dict[str, np.ndarray]) -> None:
    """Every robot point that follows a human fingertip must be its chain's end at the zero pose."""
    config = report.config
    uses: dict[str, list[str]] = {}
    for v in config.vectors:
        for link, h in zip(v.links, v.human, strict=True):
            if h in TIP_KEYPOINTS and link in P:
                uses.setdefault(link, []).append(v.name)
    for point, vectors in uses.items():
        link = point.partition("@")[0]
        moving, below = _chain(link, joints)
        far = max(moving | below, key=lambda x: np.linalg.norm(P[x]))
        short = float(np.linalg.norm(P[far]) - np.linalg.norm(P[point]))
        human = report.skeleton.tips[point]
        report.tips[point] = {"human": human, "vectors": vectors, "chain_end": far, "short_mm": round(short * 1e3, 1)}
        if short <= TIP_SLACK_M:
            continue
        where = f"{far!r}, a link below it," if far in below else f"{far!r}, on its chain,"
        report.findings.append(Finding(
            "tips", f"{point!r} follows the human {human} (vectors {vectors}) but {where} is {short * 1e3:.0f} mm "
            "further from the wrist at the zero pose: the robot finger will stop short of the human's",
            f"point those vectors (and the tip's keep-apart points) at the finger's end, {far!r} (a point on a "
            "link is written link@x,y,z, metres in its frame)",
        ))  # fmt: skip


def _finger_links(hand: HandStructure, joints: list) -> dict[str, str]:
    """{link: the tip of the robot finger it belongs to}: the links below each finger's first own joint."""
    first = {f.tip: f.joints[0] for f in hand.fingers}
    child = {j.name: j.child for j in joints}
    owner = {}
    for tip, joint in first.items():
        _, below = _chain(child[joint], joints)
        for link in (child[joint], *below):
            owner[link] = tip
    return owner


def _fingers(report: ConfigReport, joints: list, P: dict[str, np.ndarray]) -> None:
    """The config's fingers against the hand's (``handretarget.robot.hand_structure``): a robot finger in no vector, a
    human finger that drives none while the robot has one for it, two robot fingers following one human
    finger, a human finger driving the robot finger that the geometry names otherwise, and a PIP or DIP point
    away from the knuckle that stands for it."""
    config = report.config
    try:
        hand = read_hand(config.urdf, config.hand)
    except ConfigError as exc:
        report.findings.append(Finding("fingers", f"the hand's fingers could not be read from the URDF: {exc}",
                                       "check the URDF's tree: a palm with two or more fingers"))  # fmt: skip
        return
    owner = _finger_links(hand, joints)
    by_tip = {f.tip: f for f in hand.fingers}
    named = [x.partition("@")[0] for x in _named_points(config)]
    used = {owner[x] for x in named if x in owner}
    followed: dict[str, set[str]] = {}
    for v in config.vectors:
        if v.wrist_to_fingertip and v.links[1].partition("@")[0] in owner:
            human = KEYPOINT_NAMES[v.human[1]].removesuffix("_tip")
            followed.setdefault(human, set()).add(owner[v.links[1].partition("@")[0]])
    report.fingers = {f.tip: {"human": f.human, "joints": list(f.joints), "in_vectors": f.tip in used}
                      for f in hand.fingers}  # fmt: skip
    for f in hand.fingers:
        if f.tip not in used:
            report.findings.append(Finding(
                "fingers", f"the robot finger ending at {f.tip!r} (joints {list(f.joints)}) is in no vector or "
                "keep-apart point: nothing moves it", f"add wrist→tip, →PIP and →DIP vectors for it (handretarget "
                f"init-config writes them; its place across the palm makes it the {f.human or 'finger beyond five'})",
            ))  # fmt: skip
    for human, tips in followed.items():
        if len(tips) > 1:
            report.findings.append(Finding(
                "fingers", f"the human {human} drives {len(tips)} robot fingers ({sorted(tips)})",
                "follow each human finger with one robot finger: remove or rename the other vectors",
            ))  # fmt: skip
        elif (tip := next(iter(tips))) in by_tip and by_tip[tip].human not in (None, human):
            report.findings.append(Finding(
                "fingers", f"the human {human} drives the robot finger ending at {tip!r}, which by its place across "
                f"the palm is the {by_tip[tip].human}", f"check the vectors of the {human} and the "
                f"{by_tip[tip].human}: a finger named by count goes wrong where a chain is missed",
            ))  # fmt: skip
    _middle_points(report, hand, owner, P)
    said = {KEYPOINT_NAMES[v.human[1]].removesuffix("_tip") for v in config.vectors if v.wrist_to_fingertip}
    for human in (h for h in FINGERS if h not in said):
        robot = hand.finger(human)
        if robot is not None and robot.tip in used:  # (a robot finger in no vector is said above)
            report.findings.append(Finding(
                "fingers", f"the human {human} drives no robot finger, though the robot's finger ending at "
                f"{robot.tip!r} is its {human} by place", f"add a wrist→tip vector [wrist, {human}_tip] to it",
            ))  # fmt: skip


def _middle_points(report: ConfigReport, hand: HandStructure, owner: dict[str, str], P: dict) -> None:
    """A robot point following a human PIP or DIP (the thumb's MCP or IP) should sit at the knuckle
    ``hand_structure`` takes for it: on a chain of mimic joints, counting the driven joints alone puts it one
    knuckle too close to the palm."""
    by_tip = {f.tip: f for f in hand.fingers}
    for v in report.config.vectors:
        for point, h in zip(v.links, v.human, strict=True):
            name = KEYPOINT_NAMES[h]
            finger, _, kind = name.rpartition("_")
            k = {"pip": 0, "dip": 1, "mcp": 0, "ip": 1}.get(kind)
            link = point.partition("@")[0]
            if k is None or (finger == "thumb") != (kind in ("mcp", "ip")) or owner.get(link) not in by_tip:
                continue
            expected = by_tip[owner[link]].middle_points[k]
            if expected is None or point not in P or expected not in P:
                continue
            off = float(np.linalg.norm(P[point] - P[expected]))
            if off > 0.5 * np.linalg.norm(P[expected] - P[by_tip[owner[link]].base]) or off > 0.02:
                report.findings.append(Finding(
                    "fingers", f"vector {v.name!r} puts the human {name} at {point!r}, {off * 1e3:.0f} mm from the "
                    f"knuckle {expected!r} that stands for it", f"point it at {expected!r}",
                ))  # fmt: skip


def _links(report: ConfigReport, links: list[str]) -> None:
    config = report.config
    named = [config.wrist_link, *_named_points(config)]
    unknown = [n for n in dict.fromkeys(named) if n.partition("@")[0] not in links]
    for name in unknown:
        report.findings.append(Finding("links", f"{name!r} (in vectors or keep_apart) is not a link of the URDF",
                                       f"use one of its links{_near(name.partition('@')[0], links)}"))  # fmt: skip


def _urdf_files(report: ConfigReport) -> None:
    config = report.config
    light = links_without_inertial(config.urdf)
    report.links_without_inertial = light
    if light:
        mass = config.sim.missing_link_mass
        report.findings.append(Finding(
            "inertial", f"{len(light)} link(s) without <inertial>: {light}. PyBullet would give each 1 kg; "
            f"handretarget check and render give each sim.missing_link_mass = {mass:g} kg (and a 2 cm sphere's "
            "inertia) instead; retargeting does not use masses",
            "give a link with real mass an <inertial> in the URDF; a massless frame (a fingertip point) can stay "
            "as it is, or set sim: {missing_link_mass: ...} in the config",
        ))  # fmt: skip
    missing = missing_meshes(config.urdf)
    report.missing_meshes = missing
    if missing:
        report.findings.append(Finding(
            "meshes", f"{len(missing)} mesh file(s) not found from {config.urdf.parent}: {missing[:5]}"
            + (" …" if len(missing) > 5 else "") + ": handretarget check and render refuse the URDF "
            "(retargeting does not read meshes)",
            "fix the filenames or put the files there: a relative name is taken from the URDF's folder, "
            "package://PKG/… from beside the URDF or a PKG folder beside or above it, file:// and absolute "
            "paths as they are",
        ))  # fmt: skip
    unreadable = [line for line in mesh_problems(config.urdf) if not any(repr(m) in line for m in missing)]
    report.unreadable_meshes = unreadable
    if unreadable:
        report.findings.append(Finding(
            "meshes", f"{len(unreadable)} mesh file(s) cannot be read as the check loads the hand: "
            + "; ".join(unreadable[:3]) + (" …" if len(unreadable) > 3 else "") + ": handretarget check and render "
            "leave them out (a link without its visual is drawn from its collision shapes)",
            "replace each with a mesh trimesh reads (.obj, .stl, .dae, .glb, .gltf, .ply), or remove the element",
        ))  # fmt: skip


def check_config(config: VectorConfig) -> ConfigReport:
    """Every finding for ``config`` (read by ``read_vector_config``); ConfigError where the URDF cannot be
    read or the wrist link is not a fixed link of it."""
    _, links, joints = read_urdf(config.urdf)
    if config.wrist_link not in links:
        raise ConfigError(f"wrist_link: {config.wrist_link!r} is not a link of {config.urdf}"
                          f"{_near(config.wrist_link, links)}")  # fmt: skip
    try:
        check_movable_joints(config.urdf, config.joint_names, config.held)
        load_error = None
    except ConfigError as exc:
        load_error = str(exc)
    findings: list[Finding] = []
    joint_names, joint_summary = _joints(config, joints, findings)
    skeleton = _skeleton(config, links, joints, joint_names)
    report = ConfigReport(config, skeleton, findings=findings, joints=joint_summary, load_error=load_error)
    _links(report, links)
    P = dict(zip(skeleton.points, skeleton.p_wrist_points(skeleton.q_zero()), strict=True))
    _frames(report, P)
    _tips(report, joints, P)
    _fingers(report, joints, P)
    _urdf_files(report)
    middle = next((v for v in config.vectors if v.human == (0, 12) and all(x in P for x in v.links)), None)
    if middle is not None:
        length = float(np.linalg.norm(P[middle.links[1]] - P[middle.links[0]]))
        report.beta = {"config": config.objective.beta, "wrist_middle_tip_m": round(length, 4),
                       "length_ratio": round(length / HUMAN_HAND_LENGTH_M, 3)}  # fmt: skip
    else:
        report.beta = {"config": config.objective.beta}
    return report


@contextmanager
def _quiet_frame_warning():
    """The Retargeter's own frame warning at load says less than the ``frames`` finding: keep it off stderr."""
    logger = logging.getLogger("handretarget.retarget.vector")

    def drop(record: logging.LogRecord) -> bool:
        return record.funcName != "_warn_if_frames_disagree"

    logger.addFilter(drop)
    try:
        yield
    finally:
        logger.removeFilter(drop)


def human_keypoints(side: Literal["right", "left"], hand_length: float = HUMAN_HAND_LENGTH_M) -> dict[str, np.ndarray]:
    """{"zero": the flat hand, "closing": open → fist (FIST_FRAMES, 21, 3)}, metres, human wrist frame."""
    shape = HandShape(hand_length=hand_length, side=side)
    closing = pose_sequence("open_close", 2 * FIST_FRAMES - 1, shape)[:FIST_FRAMES]  # its middle frame: the fist
    return {"zero": HumanHandModel(shape).keypoints(np.zeros(20)), "closing": closing}


def retarget_fist(report: ConfigReport) -> dict | None:
    """The human fist through the config's retargeter, streamed from the open hand: {"q", "cost",
    "converged"}, or None with a ``fist`` finding where the retargeter cannot be built."""
    config = report.config
    try:
        with _quiet_frame_warning():
            retargeter = Retargeter(config)
    except ConfigError as exc:
        report.findings.append(Finding("fist", f"the retargeter cannot be built, so no fist is drawn: {exc}",
                                       "fix the findings above"))  # fmt: skip
        return None
    closing = human_keypoints(config.hand)["closing"]
    result = retargeter.retarget_batch(closing, frame="wrist", sequence=True, runs=1)
    fist = {"q": result.qpos[-1], "cost": float(result.cost[-1]), "converged": bool(result.converged[-1])}
    if not fist["converged"]:
        report.findings.append(Finding("fist", f"the retargeted fist did not converge (cost {fist['cost']:.3g})",
                                       "look at the fist in the picture; check the vectors and q_rest"))  # fmt: skip
    return fist
