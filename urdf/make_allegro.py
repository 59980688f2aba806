#!/usr/bin/env python3
"""Write the project's Allegro Hand URDFs (right and left) with primitive geometry only.

Why a generator: the retargeting solver and PyBullet need the kinematics and coarse collision shapes, not
the vendor meshes, and keeping the numbers in one table means the two hands cannot drift apart. The
numbers (joint origins, axes, limits, collision boxes, inertials) are those of the public Allegro Hand
description (allegro_hand_right.urdf / allegro_hand_left.urdf); the left hand is derived from the right in
`left_hand_joints` / `left_hand_base_boxes`, so every left/right difference is visible in code.

It also writes allegro_hand_right_coupled.urdf, the right hand with each finger's DIP following its PIP
(`<mimic>`, `COUPLED_DIP`): the project's test hand for mimic joints, as on under-actuated hands.

Usage: python urdf/make_allegro.py [--out-dir DIR]   (default DIR: the folder holding this script)
Stdlib only, so it runs before the project's virtualenv exists.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from urdf_xml import generator_main
from urdf_xml import link_lines as _link_lines
from urdf_xml import number as _num
from urdf_xml import origin as _origin
from urdf_xml import shape_lines as _shape_lines
from urdf_xml import vector as _vec

Vec3 = tuple[float, float, float]

EFFORT = 10.0  # N*m, the reference's value for every joint
VELOCITY = 3.14  # rad/s, the reference's value for every joint

PALM_XYZ_BASE = (0.0, 0.0, -0.065)  # base_link -> palm, fixed
WRIST_XYZ_PALM = (0.0, 0.0, -0.03)  # palm -> wrist, fixed
# palm and wrist are frames, not bodies; a token inertial (FRAME_INERTIAL, below) stops PyBullet from giving
# each a default 1 kg (and from printing a warning for each on every load).

TIP_SPHERE_RADIUS = 0.012  # the reference tip collision mesh is a ~12 mm radius cap
TIP_SPHERE_XYZ_TIP = (0.0, 0.0, -0.012)  # sphere centre in the tip frame: the tip frame touches its surface

RGBA_LINK = (0.2, 0.2, 0.2, 1.0)  # dark grey
RGBA_TIP = (0.95, 0.95, 0.95, 1.0)  # white
# The coupled variant: DIP joint index → (PIP joint index it follows, multiplier, offset rad); the human DIP
# flexes about 2/3 of the PIP, and the small offset exercises the offset term
COUPLED_DIP = {3: (2, 0.8, 0.05), 7: (6, 0.8, 0.05), 11: (10, 0.8, 0.05)}


@dataclass(frozen=True)
class RevoluteJoint:
    """One row of the joint table: joint i moves link_i.0 relative to its parent link."""

    xyz_parent: Vec3  # joint frame origin in the parent link frame
    rpy_parent: Vec3  # joint frame orientation in the parent link frame (URDF fixed-axis roll, pitch, yaw)
    axis_joint: Vec3  # rotation axis in the joint (= child link) frame
    lower: float  # rad
    upper: float  # rad


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in its link frame, used as both visual and collision geometry."""

    size: Vec3
    xyz_link: Vec3


@dataclass(frozen=True)
class Inertial:
    """Mass properties in the link frame: inertia is (ixx, ixy, ixz, iyy, iyz, izz) about xyz_link."""

    mass: float
    inertia: tuple[float, float, float, float, float, float]
    xyz_link: Vec3 = (0.0, 0.0, 0.0)


FRAME_INERTIAL = Inertial(1e-6, (1e-12, 0.0, 0.0, 1e-12, 0.0, 1e-12))

# Right hand, joint i -> link_i.0. Fingers: index 0-3, middle 4-7, ring 8-11, thumb 12-15.
# Joints 0, 4, 8, 12 hang off base_link; every other joint hangs off the previous link.
RIGHT_JOINTS: tuple[RevoluteJoint, ...] = (
    # index
    RevoluteJoint((0.0, 0.0435, -0.001542), (-0.08726646255, 0.0, 0.0), (0.0, 0.0, 1.0), -0.47, 0.47),
    RevoluteJoint((0.0, 0.0, 0.0164), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.196, 1.61),
    RevoluteJoint((0.0, 0.0, 0.054), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.174, 1.709),
    RevoluteJoint((0.0, 0.0, 0.0384), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.227, 1.618),
    # middle
    RevoluteJoint((0.0, 0.0, 0.0007), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -0.47, 0.47),
    RevoluteJoint((0.0, 0.0, 0.0164), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.196, 1.61),
    RevoluteJoint((0.0, 0.0, 0.054), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.174, 1.709),
    RevoluteJoint((0.0, 0.0, 0.0384), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.227, 1.618),
    # ring
    RevoluteJoint((0.0, -0.0435, -0.001542), (0.08726646255, 0.0, 0.0), (0.0, 0.0, 1.0), -0.47, 0.47),
    RevoluteJoint((0.0, 0.0, 0.0164), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.196, 1.61),
    RevoluteJoint((0.0, 0.0, 0.054), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.174, 1.709),
    RevoluteJoint((0.0, 0.0, 0.0384), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.227, 1.618),
    # thumb
    RevoluteJoint(
        (-0.0182, 0.019333, -0.045987), (0.0, -1.65806278845, -1.5707963259), (-1.0, 0.0, 0.0), 0.263, 1.396
    ),
    RevoluteJoint((-0.027, 0.005, 0.0399), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), -0.105, 1.163),
    RevoluteJoint((0.0, 0.0, 0.0177), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.189, 1.644),
    RevoluteJoint((0.0, 0.0, 0.0514), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), -0.162, 1.719),
)

# Fixed offset from the distal link frame to the fingertip frame along its z axis, per finger.
TIP_Z_DISTAL = (0.0387, 0.0387, 0.0387, 0.0543)

# Link i's box; the three non-thumb fingers share one set of four.
_FINGER_BOXES = (
    Box((0.0196, 0.0275, 0.0164), (0.0, 0.0, 0.0082)),
    Box((0.0196, 0.0275, 0.054), (0.0, 0.0, 0.027)),
    Box((0.0196, 0.0275, 0.0384), (0.0, 0.0, 0.0192)),
    Box((0.0196, 0.0269, 0.022), (0.0, 0.0, 0.0047)),
)
_THUMB_BOXES = (
    Box((0.0358, 0.034, 0.0455), (-0.0179, 0.009, 0.0145)),
    Box((0.0196, 0.0275, 0.0177), (0.0, 0.0, 0.00885)),
    Box((0.0196, 0.0275, 0.0514), (0.0, 0.0, 0.0257)),
    Box((0.0196, 0.0269, 0.04), (0.0, 0.0, 0.01125)),
)
LINK_BOXES: tuple[Box, ...] = _FINGER_BOXES * 3 + _THUMB_BOXES

RIGHT_BASE_BOXES: tuple[Box, ...] = (
    Box((0.0414, 0.112, 0.0448), (-0.009, 0.0, -0.023)),
    Box((0.0414, 0.0538, 0.0428), (-0.009, -0.0253, -0.0667)),
    Box((0.0414, 0.072, 0.013), (-0.0093, -0.00557, -0.08874)),
)

# Mass properties as published (identical for both hands). They are not all self-consistent (e.g. the
# knuckle links 4 and 8), but they only matter for dynamics, which this project does not simulate.
BASE_INERTIAL = Inertial(0.4154, (1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4))
_KNUCKLE_0 = Inertial(0.0119, (1.01666658333e-06, 0.0, 0.0, 6.47677333333e-07, 0.0, 1.01666658333e-06))
_KNUCKLE = Inertial(0.005, (5.1458e-05, 0.0, 0.0, 5.1458e-05, 0.0, 6.125e-05))
_PROXIMAL = Inertial(
    0.065, (7.95654166667e-05, 1.7199e-05, 8.75875e-06, 2.47088833333e-05, 2.413125e-05, 7.95654166667e-05)
)
_MEDIAL = Inertial(
    0.0355, (2.63979183333e-05, 6.67968e-06, 4.783625e-06, 1.34948516667e-05, 9.372e-06, 2.63979183333e-05)
)
_DISTAL_HEAVY = Inertial(
    0.0388, (3.29223173333e-05, 8.042076e-06, 5.2283e-06, 1.47493026667e-5, 1.1283525e-5, 3.29223173333e-05)
)
_DISTAL_LIGHT = Inertial(
    0.0096, (4.701248e-06, 1.255968e-06, 1.2936e-06, 3.649312e-06, 1.7622e-06, 4.701248e-06)
)
_TIP = Inertial(0.0168, (9.68e-07, 0.0, 0.0, 9.68e-07, 0.0, 9.68e-07))
LINK_INERTIALS: tuple[Inertial, ...] = (
    _KNUCKLE_0,
    _PROXIMAL,
    _MEDIAL,
    Inertial(0.02, (1e-5, 0.0, 0.0, 2e-5, 0.0, 2e-5), (0.0, 0.0, 0.01335)),
    _KNUCKLE,
    _PROXIMAL,
    _MEDIAL,
    _DISTAL_HEAVY,
    _KNUCKLE,
    _PROXIMAL,
    _MEDIAL,
    _DISTAL_LIGHT,
    Inertial(
        0.0176,
        (1.89273333333e-5, 7.16716e-06, 5.35568e-06, 1.43008213333e-05, 6.8068e-06, 1.89273333333e-05),
    ),
    Inertial(
        0.0119,
        (4.24250866667e-06, 1.032087e-06, 1.603525e-06, 4.52362633333e-06, 1.44808125e-06, 4.24250866667e-06),
    ),
    Inertial(
        0.038,
        (4.30439933333e-05, 9.57068e-06, 5.1205e-06, 1.44451933333e-05, 1.342825e-05, 4.30439933333e-05),
    ),
    _DISTAL_HEAVY,
)
TIP_INERTIALS: tuple[Inertial, ...] = (_TIP, _DISTAL_LIGHT, _TIP, _TIP)


def _mirror_xyz_y(xyz: Vec3) -> Vec3:
    """A point reflected through the x-z plane of its frame (y -> -y)."""
    return (xyz[0], -xyz[1], xyz[2])


def _mirror_rpy_y(rpy: Vec3) -> Vec3:
    """The rotation R -> M R M with M = diag(1, -1, 1): roll and yaw change sign, pitch stays."""
    return (-rpy[0], rpy[1], -rpy[2])


def _mirror_axis_y(axis: Vec3) -> Vec3:
    """A rotation axis under the y reflection: it is a pseudo-vector, so -M a."""
    return (-axis[0], axis[1], -axis[2])


def _flip_axis(axis: Vec3) -> Vec3:
    """The same joint turning the other way for a positive angle."""
    return (-axis[0], -axis[1], -axis[2])


def left_hand_joints() -> tuple[RevoluteJoint, ...]:
    """The left hand's joint table, from the right one.

    The three fingers are symmetric about the palm's x-z plane already and stay as they are. The thumb's
    base joint 12 is the mirror image of the right one (origin, orientation and axis), and joint 13 turns
    the other way. The published left hand does not mirror joint 13's origin (y stays +0.005) nor link 12's
    box; we follow it, because the fingertip test pins our kinematics to that description.
    """
    joints = list(RIGHT_JOINTS)
    j12 = joints[12]
    joints[12] = replace(
        j12,
        xyz_parent=_mirror_xyz_y(j12.xyz_parent),
        rpy_parent=_mirror_rpy_y(j12.rpy_parent),
        axis_joint=_mirror_axis_y(j12.axis_joint),
    )
    joints[13] = replace(joints[13], axis_joint=_flip_axis(joints[13].axis_joint))
    return tuple(joints)


def left_hand_base_boxes() -> tuple[Box, ...]:
    """The palm's collision boxes reflected to the other side (y -> -y)."""
    return tuple(replace(box, xyz_link=_mirror_xyz_y(box.xyz_link)) for box in RIGHT_BASE_BOXES)


def _inertial_lines(inertial: Inertial) -> list[str]:
    ixx, ixy, ixz, iyy, iyz, izz = (_num(c) for c in inertial.inertia)
    return [
        "<inertial>",
        f"  {_origin(inertial.xyz_link)}",
        f'  <mass value="{_num(inertial.mass)}"/>',
        f'  <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>',
        "</inertial>",
    ]


def _box_lines(box: Box) -> list[str]:
    """The same box as visual and collision, so what is drawn is what collides."""
    origin = _origin(box.xyz_link)
    geometry = f'<box size="{_vec(box.size)}"/>'
    return _shape_lines("visual", origin, geometry, "dark_grey") + _shape_lines(
        "collision", origin, geometry, None
    )


def _fixed_joint_lines(name: str, parent: str, child: str, xyz_parent: Vec3) -> list[str]:
    return [
        f'<joint name="{name}" type="fixed">',
        f'  <parent link="{parent}"/>',
        f'  <child link="{child}"/>',
        f"  {_origin(xyz_parent)}",
        "</joint>",
    ]


def _revolute_joint_lines(index: int, parent: str, joint: RevoluteJoint, coupled: bool = False) -> list[str]:
    mimic = []
    if coupled and index in COUPLED_DIP:
        follows, multiplier, offset = COUPLED_DIP[index]
        mimic = [f'  <mimic joint="joint_{follows}.0" multiplier="{_num(multiplier)}" offset="{_num(offset)}"/>']
    return [
        f'<joint name="joint_{index}.0" type="revolute">',
        f'  <parent link="{parent}"/>',
        f'  <child link="link_{index}.0"/>',
        f"  {_origin(joint.xyz_parent, joint.rpy_parent)}",
        f'  <axis xyz="{_vec(joint.axis_joint)}"/>',
        f'  <limit effort="{_num(EFFORT)}" lower="{_num(joint.lower)}" upper="{_num(joint.upper)}"'
        f' velocity="{_num(VELOCITY)}"/>',
        *mimic,
        "</joint>",
    ]


def urdf_text(
    robot_name: str, joints: tuple[RevoluteJoint, ...], base_boxes: tuple[Box, ...], coupled: bool = False
) -> str:
    """The whole URDF document for one hand, deterministic so the committed file can be checked."""
    body: list[str] = [
        f'<material name="dark_grey"><color rgba="{_vec(RGBA_LINK)}"/></material>',
        f'<material name="white"><color rgba="{_vec(RGBA_TIP)}"/></material>',
    ]
    base_body = _inertial_lines(BASE_INERTIAL)
    for box in base_boxes:
        base_body += _box_lines(box)
    body += _link_lines("base_link", base_body)
    body += _link_lines("palm", _inertial_lines(FRAME_INERTIAL))
    body += _fixed_joint_lines("palm_joint", "base_link", "palm", PALM_XYZ_BASE)
    body += _link_lines("wrist", _inertial_lines(FRAME_INERTIAL))
    body += _fixed_joint_lines("wrist_joint", "palm", "wrist", WRIST_XYZ_PALM)

    tip_sphere = f'<sphere radius="{_num(TIP_SPHERE_RADIUS)}"/>'
    tip_origin = _origin(TIP_SPHERE_XYZ_TIP)
    for finger, tip_z in enumerate(TIP_Z_DISTAL):
        for index in range(4 * finger, 4 * finger + 4):
            parent = "base_link" if index % 4 == 0 else f"link_{index - 1}.0"
            link_body = _inertial_lines(LINK_INERTIALS[index]) + _box_lines(LINK_BOXES[index])
            body += _link_lines(f"link_{index}.0", link_body)
            body += _revolute_joint_lines(index, parent, joints[index], coupled)
        distal = f"link_{4 * finger + 3}.0"
        tip = f"{distal}_tip"
        tip_body = (
            _inertial_lines(TIP_INERTIALS[finger])
            + _shape_lines("visual", tip_origin, tip_sphere, "white")
            + _shape_lines("collision", tip_origin, tip_sphere, None)
        )
        body += _link_lines(tip, tip_body)
        body += _fixed_joint_lines(f"joint_{4 * finger + 3}.0_tip", distal, tip, (0.0, 0.0, tip_z))

    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- Generated by urdf/make_allegro.py; do not edit. Run: python urdf/make_allegro.py -->",
        f'<robot name="{robot_name}">',
        *(f"  {line}" for line in body),
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


def documents() -> dict[str, str]:
    """The project's Allegro URDFs: {file name: text}."""
    return {
        "allegro_hand_right.urdf": urdf_text("allegro_right", RIGHT_JOINTS, RIGHT_BASE_BOXES),
        "allegro_hand_right_coupled.urdf": urdf_text("allegro_right_coupled", RIGHT_JOINTS, RIGHT_BASE_BOXES, True),
        "allegro_hand_left.urdf": urdf_text("allegro_left", left_hand_joints(), left_hand_base_boxes()),
    }


def main(argv: list[str] | None = None) -> int:
    return generator_main(__doc__, __file__, documents, argv)


if __name__ == "__main__":
    raise SystemExit(main())
