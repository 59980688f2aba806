"""The browser viewer (viser): the robot hand at a command, the human keypoints beside it at the same scale,
links in self-collision in red, the joint values and the camera image. ``Viewer.show`` draws one frame;
the live and playback viewers decide which.

viser serves the page and its WebSocket itself, on its own port, with no authentication: the viewer binds to
loopback only (reach it from elsewhere through an SSH tunnel), because what it shows is a camera's image of
a person.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from dataclasses import dataclass

import cv2
import numpy as np

from handretarget.config import MapperConfig
from handretarget.errors import InvalidInput
from handretarget.extras import missing_extra
from handretarget.network import is_loopback
from handretarget.viewer.hand_scene import HandScene
from handretarget.viewer.human_scene import HumanHand

try:
    import viser
except ImportError as exc:
    raise missing_extra("viewer", exc) from exc

log = logging.getLogger(__name__)
IMAGE_WIDTH = 320  # the camera image in the panel is shown at this width (pixels)
HUMAN_GAP_M = 0.15  # from the robot's side to the human hand's wrist, across the palm
# viser's stop() waits 6 s for its event loop; a browser that does not answer the close handshake holds it for
# websockets' close timeout (10 s), and the loop's last message would then reach stdout after our redirect ends
STOP_WAIT_S = 10.0


@dataclass(frozen=True)
class ViewFrame:
    qpos: np.ndarray | None  # (N,) rad; None: no command, the robot keeps its pose
    p_wrist: np.ndarray | None = None  # (21, 3) m, the human hand in its wrist frame; None: not shown
    image: np.ndarray | None = None  # (H, W, 3) uint8 RGB, the camera frame
    caption: str = ""  # one line: where the frame comes from and how its solve went


def decode_jpeg(data: bytes | None) -> np.ndarray | None:
    """An encoded image → (H, W, 3) uint8 RGB at ``IMAGE_WIDTH`` wide, or None if it cannot be decoded."""
    if not data:
        return None
    bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return None if bgr is None else panel_image(bgr)


def panel_image(bgr: np.ndarray) -> np.ndarray:
    """A BGR frame (H, W, 3) → (h, IMAGE_WIDTH, 3) uint8 RGB, as the panel shows it."""
    h, w = bgr.shape[:2]
    small = cv2.resize(bgr, (IMAGE_WIDTH, max(1, round(h * IMAGE_WIDTH / w))), interpolation=cv2.INTER_AREA)
    return cv2.cvtColor(small, cv2.COLOR_BGR2RGB)


def _joint_table(names, q) -> str:
    if q is None:
        return "*no command yet*"
    rows = "\n".join(f"| `{n}` | {np.degrees(v):7.1f} |" for n, v in zip(names, q, strict=True))
    return "| joint | deg |\n|:--|--:|\n" + rows


class Viewer:
    """A viser server on ``host``:``port`` (0: any free port) showing one hand at a time. ``show`` and
    ``use`` from one thread (the live or playback loop)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, title: str = "handretarget"):
        if not is_loopback(host):
            raise InvalidInput(
                f"viewer host {host!r}: the viewer has no authentication and shows camera images, so it binds to "
                "loopback only; from another machine use a tunnel: ssh -L PORT:127.0.0.1:PORT this-host"
            )
        with contextlib.redirect_stdout(sys.stderr):  # viser prints its banner; stdout is for our JSON
            self.server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        self.server.gui.configure_theme(control_width="large", dark_mode=False, show_logo=False)
        # No image-based lighting: prefiltering the environment map takes a browser without a GPU (a robot's
        # PC, CI's software WebGL) half a minute before the first picture; a sky light stands in for it.
        self.server.scene.configure_environment_map(hdri=None)
        self.server.scene.configure_default_lights(enabled=True, cast_shadow=False)
        self.server.scene.add_light_hemisphere("/sky", sky_color=(255, 255, 255), ground_color=(150, 150, 170),
                                               intensity=2.2)  # fmt: skip
        gui = self.server.gui
        self._caption = gui.add_markdown("*waiting for frames*")
        self._image = gui.add_image(np.zeros((2, 2, 3), np.uint8), label="camera", visible=False)
        self._collisions = gui.add_markdown("")
        with gui.add_folder("joints", expand_by_default=True):
            self._joints = gui.add_markdown("*no command yet*")
        self.scene: HandScene | None = None
        self.human = HumanHand(self.server, np.zeros(3))  # hidden until a frame has keypoints; placed by use
        self.q_shown: np.ndarray | None = None  # the last command shown: a frame without one keeps it
        self._closed = False

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/"

    def use(self, config: MapperConfig) -> HandScene:
        """Show ``config``'s robot (built once; another config replaces it)."""
        if self.scene is not None and self.scene.config.name == config.name:
            return self.scene
        if self.scene is not None:
            self.scene.remove()
        self.scene = HandScene(self.server, config)
        self.q_shown = None
        lo, hi = self.scene.extent()
        # the human hand on the robot's −y side, wrists level, fingers up; the camera in front of both palms
        offset = np.array([0.0, lo[1] - HUMAN_GAP_M, 0.0])
        self.human.move(offset)
        centre = 0.5 * (np.minimum(lo, offset - 0.05) + np.maximum(hi, offset + [0.0, 0.05, 0.15]))
        size = float(np.max(np.maximum(hi, offset + 0.15) - np.minimum(lo, offset - 0.05)))
        camera = self.server.initial_camera
        camera.look_at = tuple(centre)
        camera.position = tuple(centre + np.array([1.0, 0.3, 0.35]) * size)
        camera.up = (0.0, 0.0, 1.0)
        return self.scene

    def show(self, config: MapperConfig, frame: ViewFrame) -> None:
        scene = self.use(config)
        colliding, q = scene.colliding, self.q_shown
        if frame.qpos is not None and np.isfinite(frame.qpos).all():
            colliding = scene.show(frame.qpos)
            q = np.asarray(frame.qpos, dtype=np.float64)
        self.human.show(frame.p_wrist)
        with self.server.atomic():
            self._caption.content = frame.caption or " "
            if frame.image is not None:
                self._image.image = frame.image
                self._image.visible = True
            names = ", ".join(f"`{n}`" for n in colliding)
            self._collisions.content = f"**self-collision:** {names}" if colliding else "no self-collision"
            self._joints.content = _joint_table(config.joint_names, q)
        self.q_shown = q  # last: whoever sees this frame's command shown sees its caption and table too

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.scene is not None:
            self.scene.remove()
            self.scene = None
        with contextlib.redirect_stdout(sys.stderr):
            self.server.stop()
            loop = getattr(self.server._websock_server, "_server_thread", None)  # the thread its stop() joins
            if loop is not None:
                loop.join(timeout=STOP_WAIT_S)
