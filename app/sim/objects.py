"""The grasp suite's objects: primitives and compounds with plausible sizes and masses, built in PyBullet.

Every object rests on the table (z = 0) with its footprint centred on the given point. ``grasp_width`` is
what a hand closes around, measured along the object's ``grasp_axis``; ``grasp_height`` is the height above
the table where the hand takes it.

Approximations, one per object that needs one:
- mouse: a box whose two long top edges are rounded by cylinders;
- plush toy: a sphere with soft contact (PyBullet's contactStiffness/contactDamping: a contact may sink
  ~1 cm before it pushes back hard), light and high-friction, as stuffed fabric is; it does not deform;
- banana: five capsules along a circular arc (a rigid chain);
- water bottle: a hollow cylinder of 12 thin wall panels and a floor, with a neck and a cap on top, 25 g;
- tissue: a 2 mm sheet of 2 g standing in the slot of a fixed tissue box, its top 5 cm showing; the slot
  holds it by friction only, so lifting it pulls it out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from handretarget.errors import InvalidInput


@dataclass(frozen=True)
class Part:
    """One collision primitive in the object's frame (origin: footprint centre on the table)."""

    shape: str  # "sphere" | "box" | "capsule" | "cylinder"
    size: tuple[float, ...]  # sphere (r,), box half extents (x, y, z), capsule/cylinder (r, length)
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    parts: tuple[Part, ...]
    mass: float  # kg
    grasp_width: float  # m, across the grasp
    grasp_height: float  # m above the table where the hand closes
    friction: float = 0.8
    soft: bool = False  # compliant contact (see module docstring)
    holder: tuple[Part, ...] = ()  # fixed parts around the object (the tissue box)
    grasp_axis: str = "x"  # the object's own axis (x or y) along which ``grasp_width`` is measured


def _hollow_cylinder(radius: float, height: float, wall: float, panels: int = 12) -> tuple[Part, ...]:
    """A tube of ``panels`` flat wall boxes with a floor; panel width closes the polygon."""
    half_width = radius * math.tan(math.pi / panels) + wall / 2
    walls = tuple(
        Part(
            "box",
            (wall / 2, half_width, height / 2),
            (radius * math.cos(a), radius * math.sin(a), height / 2),
            (0.0, 0.0, a),
        )
        for a in np.linspace(0.0, 2 * math.pi, panels, endpoint=False)
    )
    return (*walls, Part("cylinder", (radius, wall), (0.0, 0.0, wall / 2)))


def _banana(arc_radius: float = 0.12, radius: float = 0.018, n: int = 5, span_deg: float = 80.0) -> tuple[Part, ...]:
    """Capsules tangent to a circle, lying on the table (a banana on its side), centred on the origin."""
    angles = np.radians(np.linspace(-span_deg / 2, span_deg / 2, n))
    piece = 2 * arc_radius * math.sin(math.radians(span_deg / (n - 1)) / 2)  # chord between centres
    y = arc_radius * (1 - np.cos(angles))
    return tuple(
        Part("capsule", (radius, piece), (arc_radius * math.sin(a), yi - y.mean(), radius), (0.0, math.pi / 2, a))
        for a, yi in zip(angles, y, strict=True)
    )


def _mouse() -> tuple[Part, ...]:
    w, length, h, r = 0.06, 0.105, 0.035, 0.012
    return (
        Part("box", (w / 2, length / 2, (h - r) / 2), (0.0, 0.0, (h - r) / 2)),
        Part("box", (w / 2 - r, length / 2, r / 2), (0.0, 0.0, h - r / 2)),
        Part("cylinder", (r, length), (w / 2 - r, 0.0, h - r), (math.pi / 2, 0.0, 0.0)),
        Part("cylinder", (r, length), (-(w / 2 - r), 0.0, h - r), (math.pi / 2, 0.0, 0.0)),
    )


_TISSUE_H, _TISSUE_SHOWING = 0.12, 0.05
_TISSUE_BOX_TOP = _TISSUE_H - _TISSUE_SHOWING
_SLOT = 0.0025  # the sheet is 2 mm; a quarter millimetre each side

OBJECTS: dict[str, ObjectSpec] = {
    spec.name: spec
    for spec in (
        ObjectSpec("apple", (Part("sphere", (0.0375,), (0.0, 0.0, 0.0375)),), 0.18, 0.075, 0.0375),
        ObjectSpec("peach", (Part("sphere", (0.0325,), (0.0, 0.0, 0.0325)),), 0.15, 0.065, 0.0325),
        ObjectSpec("building_block", (Part("box", (0.02, 0.02, 0.02), (0.0, 0.0, 0.02)),), 0.04, 0.04, 0.02),
        ObjectSpec("computer_mouse", _mouse(), 0.09, 0.06, 0.0175),
        ObjectSpec(
            "plush_toy", (Part("sphere", (0.045,), (0.0, 0.0, 0.045)),), 0.06, 0.09, 0.045, friction=1.2, soft=True
        ),
        ObjectSpec("banana", _banana(), 0.12, 0.036, 0.018, grasp_axis="y"),
        ObjectSpec(
            "water_bottle",
            (
                *_hollow_cylinder(0.0325, 0.17, 0.002),
                Part("cylinder", (0.014, 0.02), (0.0, 0.0, 0.18)),
                Part("cylinder", (0.015, 0.02), (0.0, 0.0, 0.20)),
            ),
            0.025,
            0.03,
            0.20,
        ),
        ObjectSpec(
            "tissue",
            (Part("box", (0.05, 0.001, _TISSUE_H / 2), (0.0, 0.0, _TISSUE_H / 2)),),
            0.002,
            0.002,
            _TISSUE_H - _TISSUE_SHOWING / 2,
            friction=1.0,
            grasp_axis="y",
            holder=(
                Part("box", (0.07, 0.03, _TISSUE_BOX_TOP / 2), (0.0, _SLOT / 2 + 0.03, _TISSUE_BOX_TOP / 2)),
                Part("box", (0.07, 0.03, _TISSUE_BOX_TOP / 2), (0.0, -_SLOT / 2 - 0.03, _TISSUE_BOX_TOP / 2)),
            ),
        ),
    )
}

_SOFT_STIFFNESS, _SOFT_DAMPING = 300.0, 10.0  # N/m, N·s/m: ~1 cm of give under the hand's squeeze
_HOLDER_FRICTION = 0.2  # the tissue box's slot: cardboard on paper


def object_spec(name: str) -> ObjectSpec:
    if name not in OBJECTS:
        raise InvalidInput(f"object: unknown {name!r}; known: {', '.join(OBJECTS)}")
    return OBJECTS[name]


def _shape(client: int, parts: tuple[Part, ...], visual: bool) -> int:
    kinds = {"sphere": pb.GEOM_SPHERE, "box": pb.GEOM_BOX, "capsule": pb.GEOM_CAPSULE, "cylinder": pb.GEOM_CYLINDER}
    args: dict[str, list] = {"shapeTypes": [], "radii": [], "halfExtents": [], "lengths": []}
    for p in parts:
        args["shapeTypes"].append(kinds[p.shape])
        args["radii"].append(p.size[0] if p.shape != "box" else 0.0)
        args["halfExtents"].append(list(p.size) if p.shape == "box" else [0.0, 0.0, 0.0])
        args["lengths"].append(p.size[1] if p.shape in ("capsule", "cylinder") else 0.0)
    frames = {
        ("visualFramePositions" if visual else "collisionFramePositions"): [list(p.xyz) for p in parts],
        ("visualFrameOrientations" if visual else "collisionFrameOrientations"): [
            list(pb.getQuaternionFromEuler(p.rpy)) for p in parts
        ],
    }
    if visual:
        return pb.createVisualShapeArray(
            args["shapeTypes"], radii=args["radii"], halfExtents=args["halfExtents"], lengths=args["lengths"],
            rgbaColors=[[0.85, 0.35, 0.2, 1.0]] * len(parts), physicsClientId=client, **frames,
        )  # fmt: skip
    return pb.createCollisionShapeArray(
        args["shapeTypes"], radii=args["radii"], halfExtents=args["halfExtents"], lengths=args["lengths"],
        physicsClientId=client, **frames,
    )  # fmt: skip


def _volume(p: Part) -> float:
    if p.shape == "sphere":
        return 4.0 / 3.0 * math.pi * p.size[0] ** 3
    if p.shape == "box":
        return 8.0 * p.size[0] * p.size[1] * p.size[2]
    r, length = p.size
    return math.pi * r * r * length + (4.0 / 3.0 * math.pi * r**3 if p.shape == "capsule" else 0.0)


def centre_of_mass(spec: ObjectSpec) -> np.ndarray:
    """(3,) in the object's frame: the parts' centres weighted by their volumes (uniform density; overlaps
    counted twice, which moves it by millimetres)."""
    volumes = np.array([_volume(p) for p in spec.parts])
    return (volumes[:, None] * np.array([p.xyz for p in spec.parts])).sum(0) / volumes.sum()


def spawn_object(
    client: int,
    spec: ObjectSpec,
    xy: tuple[float, float],
    yaw: float,
    *,
    p_world: np.ndarray | None = None,
    fixed: bool = False,
) -> int:
    """Build ``spec`` on the table of ``client`` at footprint centre ``xy`` (m) turned by ``yaw`` (rad) →
    the body id; ``p_world`` (3,) puts the footprint centre anywhere instead, ``fixed`` makes it immovable.
    Its holder, if any, is built as a fixed body in the same pose."""
    position = [float(xy[0]), float(xy[1]), 0.0] if p_world is None else [float(v) for v in p_world]
    pose = {"basePosition": position, "baseOrientation": pb.getQuaternionFromEuler((0, 0, yaw))}
    body = pb.createMultiBody(
        0.0 if fixed else spec.mass,
        _shape(client, spec.parts, visual=False),
        _shape(client, spec.parts, visual=True),
        baseInertialFramePosition=centre_of_mass(spec).tolist(),  # PyBullet's default: the body's origin
        physicsClientId=client,
        **pose,
    )
    dynamics = {"lateralFriction": spec.friction, "rollingFriction": 1e-4, "spinningFriction": 1e-3}
    if spec.soft:
        dynamics.update(contactStiffness=_SOFT_STIFFNESS, contactDamping=_SOFT_DAMPING)
    pb.changeDynamics(body, -1, physicsClientId=client, **dynamics)
    if spec.holder:
        holder = pb.createMultiBody(0.0, _shape(client, spec.holder, visual=False), physicsClientId=client, **pose)
        pb.changeDynamics(holder, -1, lateralFriction=_HOLDER_FRICTION, physicsClientId=client)
    return body
