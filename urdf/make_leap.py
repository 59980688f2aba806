#!/usr/bin/env python3
"""Write the project's LEAP Hand URDFs (right and left) with primitive geometry only.

Why a generator: the retargeting solver and PyBullet need the kinematics and coarse collision shapes, not
the vendor meshes, and one table keeps the two hands from drifting apart. The numbers (joint origins, axes,
limits, collision boxes, inertials) are those of the public LEAP Hand description (leap_hand_right.urdf),
digit for digit, so a config written for one file works on the other. The description's two mesh collision
shapes, the white fingertip pads, become boxes of their extent; links it leaves without an inertial (the
root and the tip frames) get a token one. The left hand is the right one's mirror image, derived in
`left_hand`, so every left/right difference is visible in code.

Usage: python urdf/make_leap.py [--out-dir DIR]   (default DIR: the folder holding this script)
Stdlib only, so it runs before the project's virtualenv exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from urdf_xml import generator_main
from urdf_xml import link_lines as _link_lines
from urdf_xml import number as _num
from urdf_xml import origin as _origin
from urdf_xml import shape_lines as _shape_lines
from urdf_xml import vector as _vec

Vec3 = tuple[float, float, float]

EFFORT = 0.95  # N*m, the reference's value for every joint
VELOCITY = 8.48  # rad/s, the reference's value for every joint
AXIS = (0.0, 0.0, -1.0)  # every joint of the reference turns about its child frame's -z

RGBA_LINK = (0.2, 0.2, 0.2, 1.0)  # dark grey
RGBA_TIP = (0.95, 0.95, 0.95, 1.0)  # white


@dataclass(frozen=True)
class Joint:
    """One row of the joint table (revolute unless ``fixed``); ``axis`` is in the child link's frame."""

    name: str
    parent: str
    child: str
    xyz_parent: Vec3  # joint frame origin in the parent link frame
    rpy_parent: Vec3  # joint frame orientation in the parent link frame (URDF fixed-axis roll, pitch, yaw)
    lower: float = 0.0  # rad
    upper: float = 0.0  # rad
    axis: Vec3 = AXIS
    fixed: bool = False


@dataclass(frozen=True)
class Box:
    """A box in its link frame, used as both visual and collision geometry."""

    size: Vec3
    xyz_link: Vec3
    rpy_link: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Inertial:
    """Mass properties in the link frame: inertia is (ixx, ixy, ixz, iyy, iyz, izz) about the origin."""

    mass: float
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Link:
    name: str
    inertial: Inertial
    boxes: tuple[Box, ...] = ()
    tip_box: Box | None = None  # drawn white: the fingertip pad


# Root and tip frames are frames, not bodies: a token inertial stops PyBullet from giving each a default 1 kg.
FRAME_INERTIAL = Inertial(1e-6, (1e-12, 0.0, 0.0, 1e-12, 0.0, 1e-12))

PALM = Link(
    "palm_lower",
    Inertial(0.237, (0.000354094, -0.000001193, -0.000002445, 0.000260915, -0.000002905, 0.000529257)),
    (
        Box((0.022, 0.026, 0.034), (-0.009, 0.008, -0.011)),
        Box((0.022, 0.026, 0.034), (-0.009, -0.037, -0.011)),
        Box((0.022, 0.026, 0.034), (-0.009, -0.082, -0.011)),
        Box((0.058, 0.02, 0.046), (-0.066, -0.078, -0.0115), (0.0, 0.0, -0.2967)),
        Box((0.02, 0.12, 0.03), (-0.03, -0.035, -0.003)),
        Box((0.01, 0.12, 0.02), (-0.032, -0.035, -0.024), (0.0, 0.785, 0.0)),
        Box((0.024, 0.116, 0.046), (-0.048, -0.033, -0.0115)),
        Box((0.044, 0.052, 0.046), (-0.078, -0.053, -0.0115)),
        Box((0.004, 0.036, 0.034), (-0.098, -0.009, -0.006)),
        Box((0.044, 0.056, 0.004), (-0.078, -0.003, 0.01)),
    ),
)

# The index, middle and ring fingers are one design: links mcp_joint, pip, dip, fingertip (suffixes "", _2, _3).
_MCP = (
    Inertial(0.044, (0.000011499, 0.000003049, 0.000000121, 0.000007796, 0.000000112, 0.000014759)),
    (
        Box((0.02, 0.006, 0.034), (0.0, 0.018, 0.0147)),
        Box((0.028, 0.04, 0.02), (-0.027, 0.042, 0.015)),
        Box((0.034, 0.006, 0.02), (-0.0262, 0.02, 0.0146)),
        Box((0.02, 0.024, 0.008), (-0.0295, 0.035, 0.029)),
        Box((0.014, 0.02, 0.004), (0.0, 0.005, 0.03)),
        Box((0.014, 0.02, 0.004), (0.0, 0.005, -0.001)),
    ),
)
_PIP_INERTIAL = Inertial(0.032, (0.000004798, 0.000000012, 0.000000004, 0.000002862, 0.000000011, 0.000004234))
_PIP_BOXES = (Box((0.034, 0.026, 0.022), (0.0075, -0.0002, -0.011)),)
_DIP = (
    Inertial(0.037, (0.000005542, -0.000000607, -0.000000017, 0.000005727, -0.000000023, 0.000006682)),
    (
        Box((0.016, 0.006, 0.026), (0.0, -0.02, 0.015)),
        Box((0.02, 0.004, 0.034), (0.0, -0.016, 0.015)),
        Box((0.014, 0.02, 0.004), (0.0, -0.0045, 0.03)),
        Box((0.014, 0.02, 0.004), (0.0, -0.0045, 0.0)),
        Box((0.034, 0.022, 0.026), (0.0075, -0.035, 0.015)),
    ),
)
_FINGERTIP = (
    Inertial(0.016, (0.000003368, 0.000000115, 0.0, 0.000001556, 0.0, 0.000002863)),
    (
        Box((0.02, 0.006, 0.03), (0.0, -0.017, 0.015)),
        Box((0.014, 0.022, 0.004), (0.0, -0.006, 0.03)),
        Box((0.014, 0.022, 0.004), (0.0, -0.006, -0.001)),
    ),
)
# The white pads (collision meshes in the reference) as boxes of their vertices' extent in the link frame.
FINGER_PAD = Box((0.021, 0.0306, 0.0244), (-0.0008, -0.0348, 0.0145))
THUMB_PAD = Box((0.021, 0.0306, 0.0244), (-0.0008, -0.0468, -0.0145))


def _finger_links(suffix: str) -> tuple[Link, ...]:
    return (
        Link(f"mcp_joint{suffix}", *_MCP),
        Link(f"pip{suffix}", _PIP_INERTIAL, _PIP_BOXES),
        Link(f"dip{suffix}", *_DIP),
        Link(f"fingertip{suffix}", *_FINGERTIP, tip_box=FINGER_PAD),
    )


THUMB_LINKS = (
    Link("thumb_temp_base", _PIP_INERTIAL, _PIP_BOXES),
    Link(
        "thumb_pip",
        Inertial(0.003, (0.000000593, 0.0, 0.0, 0.000000549, 0.0, 0.000000224)),
        (
            Box((0.018, 0.033, 0.004), (0.0, 0.0, -0.0015)),
            Box((0.014, 0.004, 0.02), (0.0, -0.015, -0.013)),
            Box((0.014, 0.004, 0.02), (0.0, 0.015, -0.013)),
        ),
    ),
    Link(
        "thumb_dip",
        Inertial(0.038, (0.000008474, 0.000000241, 0.000000026, 0.000003841, 0.000000025, 0.000007679)),
        (
            Box((0.02, 0.04, 0.024), (0.0, 0.0105, -0.014)),
            Box((0.02, 0.004, 0.032), (0.0, 0.031, -0.015)),
            Box((0.014, 0.02, 0.004), (0.0, 0.042, 0.001)),
            Box((0.014, 0.02, 0.004), (0.0, 0.042, -0.029)),
            Box((0.01, 0.024, 0.018), (-0.0135, 0.0175, -0.011656)),
        ),
    ),
    Link(
        "thumb_fingertip",
        Inertial(0.049, (0.000020372, -0.000000489, -0.00000003, 0.000004336, -0.000000097, 0.000019845)),
        (
            Box((0.02, 0.036, 0.024), (0.0, -0.0085, -0.015)),
            Box((0.02, 0.004, 0.03), (0.0, -0.029, -0.014)),
            Box((0.008, 0.024, 0.018), (0.015, -0.0175, -0.0115)),
        ),
        tip_box=THUMB_PAD,
    ),
)
TIP_LINKS = tuple(Link(f"{f}_tip_head", FRAME_INERTIAL) for f in ("thumb", "index", "middle", "ring"))

_FINGER_J0 = (-1.047, 1.047)  # mcp_joint -> pip: side to side (names "0", "4", "8")
_FINGER_J1 = (-0.314, 2.23)  # palm -> mcp_joint: flexion at the knuckle ("1", "5", "9")
_FINGER_J2 = (-0.506, 1.885)
_FINGER_J3 = (-0.366, 2.042)
_R_MCP_PIP = (-1.57079, 0.0, 1.57079)
_R_PALM_MCP = (1.57079, 1.57079, 0.0)
_R_PIP_DIP = (1.57079, -1.57079, 0.0)
_ZERO = (0.0, 0.0, 0.0)

BASE_JOINT = Joint("base_joint", "base", "palm_lower", (0.0, 0.038, 0.098), (0.0, -1.57079, 0.0), fixed=True)
# Per finger, in the reference's order ("0" before "1", though "1" is the one at the palm). The reference
# spells a few origins differently per finger (-0.0071 / -0.00709, -0.0361 / -0.03609): kept as written.
FINGER_JOINTS: tuple[tuple[Joint, ...], ...] = tuple(
    (
        Joint(str(4 * k), f"mcp_joint{s}", f"pip{s}", (-0.0122, 0.0381, 0.0145), _R_MCP_PIP, *_FINGER_J0),
        Joint(str(4 * k + 1), "palm_lower", f"mcp_joint{s}", (x_palm, y_palm, -0.0187), _R_PALM_MCP, *_FINGER_J1),
        Joint(str(4 * k + 2), f"pip{s}", f"dip{s}", (0.015, 0.0143, -0.013), _R_PIP_DIP, *_FINGER_J2),
        Joint(str(4 * k + 3), f"dip{s}", f"fingertip{s}", (0.0, y_tip, 0.0002), _ZERO, *_FINGER_J3),
    )
    for k, (s, x_palm, y_palm, y_tip) in enumerate(
        (("", -0.007, 0.023, -0.0361), ("_2", -0.0071, -0.0224, -0.0361), ("_3", -0.00709, -0.0678, -0.03609))
    )
)
THUMB_JOINTS: tuple[Joint, ...] = (
    Joint("12", "palm_lower", "thumb_temp_base", (-0.0693, -0.0012, -0.0216), (0.0, 1.57079, 0.0), -0.349, 2.094),
    Joint("13", "thumb_temp_base", "thumb_pip", (0.0, 0.0143, -0.013), _R_PIP_DIP, -0.47, 2.443),
    Joint("14", "thumb_pip", "thumb_dip", (0.0, 0.0145, -0.017), (-1.57079, 0.0, 0.0), -1.2, 1.9),
    Joint("15", "thumb_dip", "thumb_fingertip", (0.0, 0.0466, 0.0002), (0.0, 0.0, 3.14159), -1.34, 1.88),
)
TIP_JOINTS: tuple[Joint, ...] = (
    Joint("thumb_tip", "thumb_fingertip", "thumb_tip_head", (0.0, -0.06, -0.015), _ZERO, fixed=True),
    Joint("index_tip", "fingertip", "index_tip_head", (0.0, -0.048, 0.015), _ZERO, fixed=True),
    Joint("middle_tip", "fingertip_2", "middle_tip_head", (0.0, -0.048, 0.015), _ZERO, fixed=True),
    Joint("ring_tip", "fingertip_3", "ring_tip_head", (0.0, -0.048, 0.015), _ZERO, fixed=True),
)


@dataclass(frozen=True)
class Hand:
    """Everything one URDF holds, in the reference's element order."""

    base_joint: Joint
    palm: Link
    fingers: tuple[tuple[tuple[Link, ...], tuple[Joint, ...]], ...]  # index, middle, ring, thumb
    tip_links: tuple[Link, ...]
    tip_joints: tuple[Joint, ...]


RIGHT_HAND = Hand(
    BASE_JOINT,
    PALM,
    (
        *((_finger_links(s), joints) for s, joints in zip(("", "_2", "_3"), FINGER_JOINTS, strict=True)),
        (THUMB_LINKS, THUMB_JOINTS),
    ),
    TIP_LINKS,
    TIP_JOINTS,
)


# -- the left hand: the right one reflected through the base frame's x-z plane --------------------------------
# The reflection M_base = diag(1, -1, 1) of the whole hand is written frame by frame as T' = M_base T M_link, with
# M_link = diag(-1, 1, 1) in every link frame: a reflection across the link's y-z plane, which holds its joint's
# axis (every joint turns about its child's z) and the finger's length (the fingers run along their links' y).
# So each joint turns the other way about the same line (its axis flips sign) and the same angle gives the
# mirror-image posture, and a point with x = 0 in its link frame (the tip frames, and every point a config
# names on a finger's centre line) keeps its coordinates. Only the root joint, base -> palm_lower, joins the two
# reflections: M_base = Rz(pi)·M_link.


def _mirror_xyz_x(xyz: Vec3) -> Vec3:
    return (-xyz[0], xyz[1], xyz[2])


def _mirror_rpy_x(rpy: Vec3) -> Vec3:
    """R -> M R M with M = diag(-1, 1, 1): roll stays, pitch and yaw change sign."""
    return (rpy[0], -rpy[1], -rpy[2])


def _mirror_axis_x(axis: Vec3) -> Vec3:
    """A rotation axis is a pseudo-vector: it maps to -M a."""
    return (axis[0], -axis[1], -axis[2])


def _mirror_joint(joint: Joint) -> Joint:
    return replace(
        joint,
        xyz_parent=_mirror_xyz_x(joint.xyz_parent),
        rpy_parent=_mirror_rpy_x(joint.rpy_parent),
        axis=_mirror_axis_x(joint.axis),
    )


def _mirror_root_joint(joint: Joint) -> Joint:
    """T' = M_base T M_link = Rz(pi)·(M_link T M_link), and Rz(pi)·R(r, p, y) = R(r, p, y + pi)."""
    x, y, z = joint.xyz_parent
    r, p, yaw = _mirror_rpy_x(joint.rpy_parent)
    return replace(joint, xyz_parent=(x, -y, z), rpy_parent=(r, p, yaw + math.pi))


def _mirror_box(box: Box) -> Box:
    return replace(box, xyz_link=_mirror_xyz_x(box.xyz_link), rpy_link=_mirror_rpy_x(box.rpy_link))


def _mirror_link(link: Link) -> Link:
    """Boxes reflected in the link frame; the inertia tensor M I M (ixy and ixz change sign)."""
    ixx, ixy, ixz, iyy, iyz, izz = link.inertial.inertia
    return replace(
        link,
        inertial=replace(link.inertial, inertia=(ixx, -ixy, -ixz, iyy, iyz, izz)),
        boxes=tuple(_mirror_box(b) for b in link.boxes),
        tip_box=None if link.tip_box is None else _mirror_box(link.tip_box),
    )


def left_hand(right: Hand = RIGHT_HAND) -> Hand:
    """The mirror image of ``right``: the same names and limits, so the same angles give the mirrored posture."""
    return Hand(
        _mirror_root_joint(right.base_joint),
        _mirror_link(right.palm),
        tuple(
            (tuple(_mirror_link(link) for link in links), tuple(_mirror_joint(j) for j in joints))
            for links, joints in right.fingers
        ),
        tuple(_mirror_link(link) for link in right.tip_links),
        tuple(_mirror_joint(j) for j in right.tip_joints),
    )


# -- URDF text ---------------------------------------------------------------------------------------------
def _inertial_lines(inertial: Inertial) -> list[str]:
    ixx, ixy, ixz, iyy, iyz, izz = (_num(c) for c in inertial.inertia)
    return [
        "<inertial>",
        f"  {_origin((0.0, 0.0, 0.0))}",
        f'  <mass value="{_num(inertial.mass)}"/>',
        f'  <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>',
        "</inertial>",
    ]


def _box_lines(box: Box, material: str) -> list[str]:
    """The same box as visual and collision, so what is drawn is what collides."""
    origin = _origin(box.xyz_link, box.rpy_link)
    geometry = f'<box size="{_vec(box.size)}"/>'
    return _shape_lines("visual", origin, geometry, material) + _shape_lines("collision", origin, geometry, None)


def _link_body(link: Link) -> list[str]:
    body = _inertial_lines(link.inertial)
    for box in link.boxes:
        body += _box_lines(box, "dark_grey")
    if link.tip_box is not None:
        body += _box_lines(link.tip_box, "white")
    return body


def _joint_lines(joint: Joint) -> list[str]:
    lines = [
        f'<joint name="{joint.name}" type="{"fixed" if joint.fixed else "revolute"}">',
        f'  <parent link="{joint.parent}"/>',
        f'  <child link="{joint.child}"/>',
        f"  {_origin(joint.xyz_parent, joint.rpy_parent)}",
    ]
    if not joint.fixed:
        lines += [
            f'  <axis xyz="{_vec(joint.axis)}"/>',
            f'  <limit effort="{_num(EFFORT)}" lower="{_num(joint.lower)}" upper="{_num(joint.upper)}"'
            f' velocity="{_num(VELOCITY)}"/>',
        ]
    return [*lines, "</joint>"]


def urdf_text(robot_name: str, hand: Hand) -> str:
    """The whole URDF document for one hand, deterministic so the committed file can be checked."""
    body: list[str] = [
        f'<material name="dark_grey"><color rgba="{_vec(RGBA_LINK)}"/></material>',
        f'<material name="white"><color rgba="{_vec(RGBA_TIP)}"/></material>',
    ]
    body += _link_lines("base", _inertial_lines(FRAME_INERTIAL))
    body += _joint_lines(hand.base_joint)
    body += _link_lines(hand.palm.name, _link_body(hand.palm))
    for links, joints in hand.fingers:
        for link in links:
            body += _link_lines(link.name, _link_body(link))
        for joint in joints:
            body += _joint_lines(joint)
    for link in hand.tip_links:
        body += _link_lines(link.name, _link_body(link))
    for joint in hand.tip_joints:
        body += _joint_lines(joint)
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- Generated by urdf/make_leap.py; do not edit. Run: python urdf/make_leap.py -->",
        f'<robot name="{robot_name}">',
        *(f"  {line}" for line in body),
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


def documents() -> dict[str, str]:
    """The project's LEAP URDFs: {file name: text}."""
    return {
        "leap_hand_right.urdf": urdf_text("leap_right", RIGHT_HAND),
        "leap_hand_left.urdf": urdf_text("leap_left", left_hand()),
    }


def main(argv: list[str] | None = None) -> int:
    return generator_main(__doc__, __file__, documents, argv)


if __name__ == "__main__":
    raise SystemExit(main())
