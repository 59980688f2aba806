"""The human hand in a viser scene: its 21 keypoints and bones, in its wrist frame (the scene's world),
metres, beside the robot. Keypoints come in any frame the service takes them in and are moved here."""

from __future__ import annotations

from typing import Literal

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.extras import missing_extra
from handretarget.human.keypoints import BONES, image_to_metric
from handretarget.human.wrist_frame import to_wrist_frame

try:
    import viser
except ImportError as exc:
    raise missing_extra("viewer", exc) from exc

JOINT_COLOUR, BONE_COLOUR = (45, 45, 55), (120, 130, 150)  # dark and grey: red marks collisions
POINT_SIZE_M = 0.008


def wrist_keypoints(
    values: np.ndarray, frame: str | None, side: Literal["right", "left"], image_size=None
) -> np.ndarray | None:
    """Keypoints (21, 3) as given (``frame``: world, wrist, or image landmarks with ``image_size``) → (21, 3)
    metres in the wrist frame; None where they span no palm (nothing to draw)."""
    p = np.asarray(values, dtype=np.float64)[None]
    try:
        if frame == "wrist":
            return p[0] - p[0, 0]
        if frame == "image":
            if image_size is None:
                return None
            p = image_to_metric(p, tuple(image_size))
        return to_wrist_frame(p, side)[0]
    except InvalidInput:
        return None


def _xyz(offset) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in offset)
    return (x, y, z)


class HumanHand:
    """The keypoints under ``root``, at ``offset`` (3,) m in the scene's world; ``show(None)`` hides them."""

    def __init__(self, server: viser.ViserServer, offset, root: str = "/human"):
        self.server = server
        self._root = server.scene.add_frame(root, show_axes=False, position=_xyz(offset))
        zeros = np.zeros((21, 3), np.float32)
        self._points = server.scene.add_point_cloud(f"{root}/keypoints", points=zeros, colors=JOINT_COLOUR,
                                                    point_size=POINT_SIZE_M, point_shape="circle")  # fmt: skip
        segments = np.zeros((len(BONES), 2, 3), np.float32)
        self._bones = server.scene.add_line_segments(f"{root}/bones", points=segments, colors=BONE_COLOUR,
                                                     thickness=3.0, thickness_units="screen")  # fmt: skip
        self._root.visible = False

    def move(self, offset) -> None:
        self._root.position = _xyz(offset)

    def show(self, p_wrist: np.ndarray | None) -> None:
        """p_wrist (21, 3) m in the wrist frame, or None: no hand."""
        if p_wrist is None:
            self._root.visible = False
            return
        p = np.asarray(p_wrist, dtype=np.float32)
        with self.server.atomic():
            self._points.points = p
            self._bones.points = p[np.array(BONES)]
            self._root.visible = True
