#!/usr/bin/env python3
"""Write the three-finger hand's URDF from its D-H table and palm layout (app/robot/three_finger.py).

Why a generator: the closed-form IK and this URDF must describe one hand, so every joint origin here is the
constant part of a D-H matrix, Trans_x(a_i)·Rot_x(α_i), read from the module, and every base from
T_PALM_BASES. URDF link i is D-H frame i−1 turned by θi; joint i turns about its z. Geometry is primitive:
a box palm, a box per link, a sphere at each tip (the tip frame touches its surface, as on the Allegro).
Masses are chosen, for a plausible load in PyBullet; the project does not simulate dynamics with them.

Usage: python urdf/make_three_finger.py [--out-dir DIR]   (default DIR: the folder holding this script)
Needs the project's virtualenv (numpy and the app package).
"""

from __future__ import annotations

import math

import numpy as np
from urdf_xml import generator_main
from urdf_xml import link_lines as _link_lines
from urdf_xml import number as _num
from urdf_xml import origin as _origin
from urdf_xml import shape_lines as _shape_lines
from urdf_xml import vector as _vec

from handretarget.robot.three_finger import DH_ALPHA_RAD, FINGER_DIMS, FINGER_LIMITS, N_FINGERS, T_PALM_BASES

FILENAME = "three_finger_hand.urdf"
EFFORT = 2.0  # N*m, chosen
VELOCITY = 3.0  # rad/s, chosen

PALM_SIZE = (0.09, 0.08, 0.02)  # m; its top face is the palm frame's z = 0
PALM_MASS = 0.4  # kg
LINK_WIDTH = 0.016  # m, square section of every finger link
LINK_MASSES = (0.02, 0.04, 0.03)  # kg, links 1..3
TIP_RADIUS = 0.008  # m
TIP_MASS = 0.005  # kg
# Base and palm-side frames are frames, not bodies: a token inertial stops PyBullet from giving each a default
# 1 kg (and from printing a warning for each on every load).
FRAME_MASS = 1e-6
FRAME_INERTIA = 1e-12

RGBA_LINK = (0.2, 0.2, 0.2, 1.0)  # dark grey
RGBA_TIP = (0.95, 0.95, 0.95, 1.0)  # white


def rpy_from_matrix(R: np.ndarray) -> tuple[float, float, float]:
    """URDF (roll, pitch, yaw) with R = Rz(yaw)·Ry(pitch)·Rx(roll); at pitch = ±90° roll is set to 0."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:  # gimbal lock: only yaw ∓ roll is defined
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _inertial_lines(mass: float, diagonal, xyz=(0.0, 0.0, 0.0)) -> list[str]:
    ixx, iyy, izz = (_num(c) for c in diagonal)
    return [
        "<inertial>",
        f"  {_origin(xyz)}",
        f'  <mass value="{_num(mass)}"/>',
        f'  <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>',
        "</inertial>",
    ]


def _box_body(mass: float, size, xyz) -> list[str]:
    """Inertial of a solid box and the same box as visual and collision, so what is drawn is what collides."""
    a, b, c = size
    diagonal = (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)
    geometry = f'<box size="{_vec(size)}"/>'
    return [
        *_inertial_lines(mass, diagonal, xyz),
        *_shape_lines("visual", _origin(xyz), geometry, "dark_grey"),
        *_shape_lines("collision", _origin(xyz), geometry, None),
    ]


def _joint_lines(name: str, kind: str, parent: str, child: str, origin: str, extra: list[str]) -> list[str]:
    return [
        f'<joint name="{name}" type="{kind}">',
        f'  <parent link="{parent}"/>',
        f'  <child link="{child}"/>',
        f"  {origin}",
        *(f"  {line}" for line in extra),
        "</joint>",
    ]


def _finger_lines(k: int) -> list[str]:
    """Finger k (1-based): base frame on the palm, three D-H links, tip frame."""
    dims, limits = FINGER_DIMS[k - 1], FINGER_LIMITS[k - 1]
    T_palm_base = T_PALM_BASES[k - 1]
    lengths = (dims.l1, dims.l2, dims.l3)
    frame = _inertial_lines(FRAME_MASS, (FRAME_INERTIA,) * 3)
    base = f"finger{k}_base"
    lines = _link_lines(base, frame)
    lines += _joint_lines(
        f"{base}_joint", "fixed", "palm", base, _origin(T_palm_base[:3, 3], rpy_from_matrix(T_palm_base[:3, :3])), []
    )
    parent, origin = base, _origin((0.0, 0.0, 0.0))  # joint 1 sits at the D-H base frame
    for i in range(3):
        link = f"finger{k}_link{i + 1}"
        box_length = lengths[i] - (TIP_RADIUS if i == 2 else 0.0)  # the distal box ends at the tip sphere's centre
        lines += _link_lines(
            link, _box_body(LINK_MASSES[i], (box_length, LINK_WIDTH, LINK_WIDTH), (box_length / 2, 0, 0))
        )
        limit = (
            f'<limit effort="{_num(EFFORT)}" lower="{_num(limits.lower[i])}" upper="{_num(limits.upper[i])}"'
            f' velocity="{_num(VELOCITY)}"/>'
        )
        lines += _joint_lines(
            f"finger{k}_joint{i + 1}", "revolute", parent, link, origin, ['<axis xyz="0 0 1"/>', limit]
        )
        parent, origin = link, _origin((lengths[i], 0.0, 0.0), (DH_ALPHA_RAD[i], 0.0, 0.0))  # Trans_x(a)·Rot_x(α)
    tip = f"finger{k}_tip"
    sphere, sphere_origin = f'<sphere radius="{_num(TIP_RADIUS)}"/>', _origin((-TIP_RADIUS, 0.0, 0.0))
    tip_inertia = (0.4 * TIP_MASS * TIP_RADIUS**2,) * 3
    lines += _link_lines(
        tip,
        [
            *_inertial_lines(TIP_MASS, tip_inertia, (-TIP_RADIUS, 0.0, 0.0)),
            *_shape_lines("visual", sphere_origin, sphere, "white"),
            *_shape_lines("collision", sphere_origin, sphere, None),
        ],
    )
    lines += _joint_lines(f"{tip}_joint", "fixed", parent, tip, origin, [])
    return lines


def urdf_text() -> str:
    """The whole URDF document, deterministic so the committed file can be checked."""
    body = [
        f'<material name="dark_grey"><color rgba="{_vec(RGBA_LINK)}"/></material>',
        f'<material name="white"><color rgba="{_vec(RGBA_TIP)}"/></material>',
        *_link_lines("palm", _box_body(PALM_MASS, PALM_SIZE, (0.0, 0.0, -PALM_SIZE[2] / 2))),
    ]
    for k in range(1, N_FINGERS + 1):
        body += _finger_lines(k)
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- Generated by urdf/make_three_finger.py; do not edit. Run: python urdf/make_three_finger.py -->",
        '<robot name="three_finger_hand">',
        *(f"  {line}" for line in body),
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    return generator_main(__doc__, __file__, lambda: {FILENAME: urdf_text()}, argv)


if __name__ == "__main__":
    raise SystemExit(main())
