"""Small robot hands written as URDFs for the tests, with each structure a real hand has and init-config must
read: fingers of one driven joint and mimic followers (the Inspire and Ability hands), a palm behind two wrist
joints (the Shadow hand), a finger whose flexion joints are partly mimics (the Schunk SVH's), meshes in .glb and
.stl, a link that overlaps the palm at rest.

The palm frame has the human wrist frame's axes: x out of the palm, y toward the thumb (right hand), z along
the fingers; flexion turns a finger toward +x. Every link has a box collision and an inertial.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

FINGER_BASES = {"index": 0.03, "middle": 0.01, "ring": -0.01, "little": -0.03}  # y (m) of each base, z = 0.09
PHALANGES = (0.045, 0.028, 0.022)  # proximal, middle, distal (m)
THUMB_PHALANGES = (0.04, 0.032, 0.028)


@dataclass(frozen=True)
class Finger:
    """kinds: abduction then three flexions, each "driven", "mimic" (follows the finger's first driven flexion,
    or ``mimic_of``) or "none" (no such joint: the phalanges join there)."""

    name: str
    kinds: tuple[str, str, str, str] = ("driven", "driven", "driven", "driven")
    mimic_of: str | None = None  # a joint of another finger that this finger's first mimic follows


@dataclass
class HandSpec:
    fingers: tuple[Finger, ...] = tuple(Finger(n) for n in ("thumb", *FINGER_BASES))
    wrist_joints: int = 0  # revolute joints root → forearm → … → palm
    visual_mesh: str | None = None  # a file beside the URDF, drawn as the palm's visual
    collision_mesh: str | None = None  # likewise, the palm's collision
    thumb_overlaps_palm: bool = False  # the thumb's base link's box reaches into the palm's at rest
    prefix: str = ""
    extra: list[str] = field(default_factory=list)  # more URDF lines inside <robot>


def _inertial() -> str:
    return ('<inertial><origin xyz="0 0 0"/><mass value="0.02"/>'
            '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>')  # fmt: skip


def _box(size: tuple[float, float, float], xyz: tuple[float, float, float]) -> str:
    return (f'<collision><origin xyz="{" ".join(map(str, xyz))}"/><geometry><box size="{" ".join(map(str, size))}"/>'
            "</geometry></collision>")  # fmt: skip


def _link(name: str, *body: str) -> str:
    return f'<link name="{name}">{_inertial()}{"".join(body)}</link>'


def _joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(0, 1, 0), limits=(0.0, 1.5), mimic=None):
    lines = [f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>',
             f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>']  # fmt: skip
    if kind != "fixed":
        lines.append(f'<axis xyz="{" ".join(map(str, axis))}"/>'
                     f'<limit lower="{limits[0]}" upper="{limits[1]}" effort="1" velocity="3"/>')  # fmt: skip
    if mimic is not None:
        lines.append(f'<mimic joint="{mimic[0]}" multiplier="{mimic[1]}" offset="0"/>')
    lines.append("</joint>")
    return "".join(lines)


def _finger(f: Finger, palm: str, p: str) -> list[str]:
    """A finger's links and joints: its base on the palm, abduction about x, flexions about y; a joint left out
    ("none") fuses the phalanges there, so the tip stays where the finger ends."""
    lengths = THUMB_PHALANGES if f.name == "thumb" else PHALANGES
    # the thumb: its base beside the palm's thumb side, pointing up and out toward +y, 45° off the fingers
    thumb = f.name == "thumb"
    xyz = (0.01, 0.05, 0.02) if thumb else (0.0, FINGER_BASES[f.name], 0.09)
    rpy = (-0.785, 0, 0) if thumb else (0, 0, 0)
    at = {"abd": 0.0, "mcp": 0.0, "pip": lengths[0], "dip": lengths[0] + lengths[1]}  # along the finger (m)
    parts, parent, where, driver = [], palm, 0.0, None
    for name, kind in zip(("abd", "mcp", "pip", "dip"), f.kinds, strict=True):
        if kind == "none":
            continue
        joint, link = f"{p}{f.name}_{name}", f"{p}{f.name}_{name}_link"
        mimic = None
        if kind == "mimic":
            mimic = (driver, 0.8) if driver is not None else (f.mimic_of, 1.0)
            if mimic[0] is None:
                raise ValueError(f"{f.name}: a mimic joint before any driven joint needs mimic_of")
        elif name != "abd" and driver is None:
            driver = joint
        on_palm = parent == palm
        axis, limits = ((1, 0, 0), (-0.3, 0.3)) if name == "abd" else ((0, 1, 0), (0.0, 1.5))
        parts.append(_joint(joint, "revolute", parent, link, xyz if on_palm else (0, 0, at[name] - where),
                            rpy if on_palm else (0, 0, 0), axis, limits, mimic))  # fmt: skip
        box = _box((0.01, 0.01, 0.01), (0, 0, 0)) if name == "abd" else _box((0.012, 0.012, 0.018), (0, 0, 0.012))
        parts.append(_link(link, box))
        parent, where = link, at[name]
    tip = f"{p}{f.name}_tip"
    parts.append(_joint(f"{p}{f.name}_tip_joint", "fixed", parent, tip, (0, 0, sum(lengths) - where)))
    parts.append(_link(tip))
    return parts


def hand_urdf(path: Path, spec: HandSpec | None = None) -> Path:
    """Write the hand of ``spec`` to ``path`` (a .urdf); returns it."""
    spec = spec or HandSpec()
    p = spec.prefix
    parts = ['<?xml version="1.0"?>', f'<robot name="{path.stem}">']
    parent = f"{p}root"
    parts.append(_link(parent))
    for k in range(spec.wrist_joints):
        child = f"{p}forearm_{k}"
        axis = (0, 1, 0) if k % 2 == 0 else (1, 0, 0)
        parts.append(_joint(f"{p}wrist_{k}", "revolute", parent, child, (0, 0, 0.03), axis=axis, limits=(-0.5, 0.5)))
        parts.append(_link(child))
        parent = child
    palm = f"{p}palm"
    palm_body = [_box((0.02, 0.08, 0.07), (0, 0, 0.045))]
    if spec.visual_mesh:
        palm_body.append(f'<visual><geometry><mesh filename="{spec.visual_mesh}"/></geometry></visual>')
    if spec.collision_mesh:
        palm_body.append(f'<collision><geometry><mesh filename="{spec.collision_mesh}"/></geometry></collision>')
    parts.append(_joint(f"{p}palm_joint", "fixed", parent, palm, (0, 0, 0.01 if spec.wrist_joints else 0)))
    parts.append(_link(palm, *palm_body))
    for f in spec.fingers:
        parts += _finger(f, palm, p)
    if spec.thumb_overlaps_palm:
        # a knob on the thumb's second link (not the palm's child, whose contacts PyBullet skips) reaching 1 cm
        # into the palm's box, as a real mesh often does at rest
        name = f"{p}thumb_mcp_link"
        parts = [x.replace(f'<link name="{name}">{_inertial()}', f'<link name="{name}">{_inertial()}'
                           + _box((0.01, 0.03, 0.01), (0, -0.015, 0))) for x in parts]  # fmt: skip
    parts += spec.extra
    parts.append("</robot>")
    path.write_text("\n".join(parts))
    return path
