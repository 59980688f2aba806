"""The robot hand in a viser scene: each link's visual shapes (meshes, boxes, cylinders, spheres) from
PyBullet's reading of the URDF, posed by the same ``SimHand`` the check uses, mimic joints included.

The scene's world frame is the human wrist frame placed on the robot (the config's ``wrist_link`` and
``R_robot_human``): fingers along +z, the palm facing +x, so the robot and the human keypoints drawn
beside it are seen alike. Links in self-collision at the shown command are painted red.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import cast

import numpy as np
import pybullet as pb
import trimesh
from scipy.spatial.transform import Rotation

from handretarget.extras import missing_extra
from handretarget.sim.colours import link_colours
from handretarget.sim.hand import SimHand
from handretarget.sim.render import config_wrist_frame, human_axes_on_robot

try:
    import viser
except ImportError as exc:
    raise missing_extra("viewer", exc) from exc

COLLIDING = (0.90, 0.10, 0.10)


def _wxyz(q_xyzw) -> tuple[float, float, float, float]:
    x, y, z, w = q_xyzw
    return (w, x, y, z)


def _xyz(v) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in v)
    return (x, y, z)


def _rgb255(rgb) -> tuple[int, int, int]:
    r, g, b = (int(round(255 * c)) for c in rgb)
    return (r, g, b)


class HandScene:
    """One robot hand under ``root`` in ``server``'s scene. ``show(q)`` poses it; call from one thread."""

    def __init__(self, server: viser.ViserServer, config, root: str = "/robot"):
        self.server, self.config, self.root = server, config, root
        self.hand = SimHand.from_config(config)
        hand = self.hand
        hand.reset(np.zeros(len(config.joint_names)))
        self.R_base_human = human_axes_on_robot(hand, *config_wrist_frame(config))
        self.links = sorted({v[1] for v in pb.getVisualShapeData(hand.body, physicsClientId=hand.client)})
        colours = link_colours(hand.body, hand.client, hand.joint_index)
        self.colours = {link: _rgb255(colours[link]) for link in self.links}
        self._root = server.scene.add_frame(root, show_axes=False, wxyz=self._world_wxyz(), position=(0, 0, 0))
        self._frames: dict[int, viser.FrameHandle] = {}
        self._shapes: dict[int, list] = {link: [] for link in self.links}
        for k, v in enumerate(pb.getVisualShapeData(hand.body, physicsClientId=hand.client)):
            link = v[1]
            if link not in self._frames:
                self._frames[link] = server.scene.add_frame(f"{root}/{hand.link_names[link]}", show_axes=False)
            shape = self._add_shape(f"{root}/{hand.link_names[link]}/visual_{k}", v, self.colours[link])
            if shape is not None:
                self._shapes[link].append(shape)
        self.colliding: list[str] = []  # before the first show: every link in its own colour
        self.show(np.zeros(len(config.joint_names)))

    def _world_wxyz(self) -> tuple[float, float, float, float]:
        """The base frame's orientation in the scene's world (the human wrist frame)."""
        return _wxyz(Rotation.from_matrix(self.R_base_human.T).as_quat())

    def _add_shape(self, name: str, v, colour):
        """One PyBullet visual shape row → a viser node at its pose in the link's (inertial) frame."""
        kind, dims, mesh_file = v[2], v[3], v[4].decode() if isinstance(v[4], bytes) else v[4]
        position, wxyz = _xyz(v[5]), _wxyz(v[6])
        scene = self.server.scene
        if kind == pb.GEOM_BOX:
            return scene.add_box(name, color=colour, dimensions=_xyz(dims), position=position, wxyz=wxyz)
        if kind == pb.GEOM_SPHERE:
            return scene.add_icosphere(name, radius=float(dims[0]), color=colour, position=position, wxyz=wxyz)
        if kind in (pb.GEOM_CYLINDER, pb.GEOM_CAPSULE):
            return scene.add_cylinder(name, radius=float(dims[1]), height=float(dims[0]), color=colour,
                                      position=position, wxyz=wxyz)  # fmt: skip
        if kind == pb.GEOM_MESH and mesh_file and Path(mesh_file).is_file():
            mesh = cast(trimesh.Trimesh, trimesh.load(mesh_file, force="mesh"))  # force="mesh": one Trimesh
            vertices = np.asarray(mesh.vertices, dtype=np.float32) * np.asarray(dims, dtype=np.float32)
            return scene.add_mesh_simple(name, vertices, np.asarray(mesh.faces, dtype=np.uint32), color=colour,
                                         position=position, wxyz=wxyz)  # fmt: skip
        return None

    def show(self, q: np.ndarray) -> list[str]:
        """Pose the hand at q (N,) rad; returns the links it shows in self-collision (painted red)."""
        hand = self.hand
        hand.reset(q)
        moving = [link for link in self.links if link >= 0]
        states = pb.getLinkStates(hand.body, moving, computeForwardKinematics=True, physicsClientId=hand.client)
        poses = dict(zip(moving, ((s[0], s[1]) for s in states), strict=True))
        if -1 in self.links:
            poses[-1] = pb.getBasePositionAndOrientation(hand.body, physicsClientId=hand.client)
        colliding = {name for c in hand.self_collisions() for name in (c.link_a, c.link_b)}
        changed = colliding.symmetric_difference(self.colliding)
        with self.server.atomic():
            for link, (p, q_xyzw) in poses.items():
                time.sleep(0)  # hand the GIL to a waiting solver thread between links
                frame = self._frames[link]
                frame.position, frame.wxyz = tuple(p), _wxyz(q_xyzw)
                name = hand.link_names[link]
                if name in changed:  # only what changed goes to the browser
                    for shape in self._shapes[link]:
                        shape.color = _rgb255(COLLIDING) if name in colliding else self.colours[link]
        self.colliding = sorted(colliding)
        return self.colliding

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) (3,) of the hand at its current pose, in the scene's world frame."""
        hand = self.hand
        boxes = [pb.getAABB(hand.body, link, physicsClientId=hand.client) for link in [-1, *self.links]]
        corners = np.array([[(b[0], b[1])[(k >> a) & 1][a] for a in range(3)] for b in boxes for k in range(8)])
        p_world = corners @ self.R_base_human  # rows: base → world (R_world_base = R_base_humanᵀ)
        return p_world.min(axis=0), p_world.max(axis=0)

    def remove(self) -> None:
        self._root.remove()
        self.hand.close()
