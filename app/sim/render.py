"""Pictures of the simulated hand: PyBullet's TinyRenderer (CPU, no window), shaded, one colour per finger.

The camera looks at the robot hand the way a camera looks at a human hand. ``HandRenderer.look_from`` takes
the human wrist frame's axes in a camera's frame (``R_cam_wrist``, camera axes as OpenCV's: x right, y down,
z forward) and puts the virtual camera where it sees the robot's wrist frame the same way, the two wrist
frames related by the config's ``R_robot_human``: the palm the camera sees is the palm it shows. Without a
view, a fixed default (``DEFAULT_R_CAM_WRIST``). ``SideBySideWriter`` estimates that rotation from each
frame's keypoints and smooths it over frames (``ViewFollower``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Literal

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.keypoints import BONES, image_to_metric
from handretarget.human.wrist_frame import estimate_R_world_wrist
from handretarget.robot.urdf import rpy_xyz_matrix
from handretarget.sim.capabilities import HasWristFrame
from handretarget.sim.colours import COLOUR_MODES, link_colours
from handretarget.sim.hand import SimHand
from handretarget.sim.params import SimParams

FOV_DEG = 35.0
MARGIN = 1.08  # the hand's box at q = 0 fills 1/MARGIN of the picture's height or width
# The palm faces the camera, fingers up (wrist x toward the camera, z up); then turned 20° about the fingers
# toward the thumb side and seen from 15° above, so that fingers in front of one another stay apart.
_PALM_TO_CAMERA = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
DEFAULT_R_CAM_WRIST = Rotation.from_euler("xy", [-15.0, 20.0], degrees=True).as_matrix() @ _PALM_TO_CAMERA
BACKGROUND_TOP, BACKGROUND_BOTTOM = (246, 247, 250), (216, 222, 232)  # uint8 RGB, a soft vertical gradient
# Light from above and beside the camera, so the sides it sees are lit and creases shade
LIGHT = {"lightAmbientCoeff": 0.5, "lightDiffuseCoeff": 0.6, "lightSpecularCoeff": 0.08, "lightColor": [1, 1, 1]}


def config_wrist_frame(config: object) -> tuple[str | None, np.ndarray | None]:
    """A config's human wrist frame on the robot: (``wrist_link``, ``R_robot_human_rpy`` as a (3, 3) matrix)
    where it declares one (``HasWristFrame``); (None, None) for configs without one."""
    if not isinstance(config, HasWristFrame):
        return None, None
    return config.wrist_link, rpy_xyz_matrix(config.R_robot_human_rpy, (0.0, 0.0, 0.0))[:3, :3].numpy()


def human_axes_on_robot(hand: SimHand, wrist_link: str | None, R_robot_human: np.ndarray | None) -> np.ndarray:
    """(3, 3): the human wrist frame's axes in the robot's base frame, at the hand's current joints — the wrist
    link's axes (the base's without one) turned by ``R_robot_human`` (identity without one)."""
    R_base_wrist = np.eye(3)
    if wrist_link is not None:
        index = {name: i for i, name in hand.link_names.items()}
        if wrist_link not in index:
            raise ConfigError(f"wrist_link: {wrist_link!r} is not in the hand; links: {sorted(index)}")
        if index[wrist_link] >= 0:
            state = pb.getLinkState(hand.body, index[wrist_link], computeForwardKinematics=True,
                                    physicsClientId=hand.client)  # fmt: skip
            R_base_wrist = np.array(pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    R_rh = np.eye(3) if R_robot_human is None else np.asarray(R_robot_human, dtype=float)
    return R_base_wrist @ R_rh


class HandRenderer:
    """Renders joint configurations of one hand to RGB images; one PyBullet client, reused for every frame.

    ``wrist_link`` and ``R_robot_human`` (3, 3) place the human wrist frame on the robot (defaults: the base
    link, identity; ``from_config`` takes the config's wrist frame); ``side`` is the human hand's. ``colours``:
    "auto" keeps the URDF's colours where they tell links apart, else paints fingers; "urdf", "fingers".
    ``supersample`` renders that many times larger and averages down, smoothing the edges (2: five times the
    time a frame takes). ``held`` and ``params`` as ``SimHand``'s (``from_config`` passes the config's)."""

    def __init__(
        self,
        urdf: str | Path,
        joint_names: Sequence[str],
        width: int = 480,
        height: int = 480,
        *,
        wrist_link: str | None = None,
        R_robot_human: np.ndarray | None = None,
        side: Literal["right", "left"] = "right",
        colours: Literal["auto", "urdf", "fingers"] = "auto",
        supersample: int = 1,
        held: Sequence[str] = (),
        params: SimParams | None = None,
    ):
        if colours not in COLOUR_MODES:
            raise InvalidInput(f"colours: {colours!r} is not one of {list(COLOUR_MODES)}")
        self.hand = SimHand(urdf, joint_names, params, held=held)
        self.width, self.height, self.side = width, height, side
        self.supersample = max(1, int(supersample))
        client, body = self.hand.client, self.hand.body
        self.hand.reset(np.zeros(len(joint_names)))
        links = [-1, *range(pb.getNumJoints(body, physicsClientId=client))]
        boxes = np.array([pb.getAABB(body, link, physicsClientId=client) for link in links])
        lo, hi = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
        self._corners = np.array([[(lo, hi)[(k >> a) & 1][a] for a in range(3)] for k in range(8)])  # base frame
        self._far = 2.0 * float(np.linalg.norm(hi - lo)) / math.tan(math.radians(FOV_DEG) / 2)
        try:
            self.R_base_human = human_axes_on_robot(self.hand, wrist_link, R_robot_human)
        except ConfigError:
            self.close()
            raise
        self.projection = pb.computeProjectionMatrixFOV(
            FOV_DEG, width / height, 0.01, self._far, physicsClientId=client
        )
        for link, rgb in link_colours(body, client, self.hand.joint_index, colours).items():
            pb.changeVisualShape(body, link, rgbaColor=[*rgb, 1.0], physicsClientId=client)
        t = np.linspace(0.0, 1.0, height * self.supersample)[:, None, None]
        top, bottom = np.array(BACKGROUND_TOP, float), np.array(BACKGROUND_BOTTOM, float)
        column = np.rint((1 - t) * top + t * bottom).astype(np.uint8)
        self._background = np.ascontiguousarray(np.broadcast_to(column, (len(t), width * self.supersample, 3)))
        self.look_from(None)

    @classmethod
    def from_config(cls, config, width: int = 480, height: int = 480, **options) -> HandRenderer:
        """A renderer for a robot config: its URDF and joints; where it has one (``HasWristFrame``: vector,
        Cartesian, hybrid configs), its wrist frame, so that ``look_from`` shows the palm the camera sees."""
        wrist_link, R_robot_human = config_wrist_frame(config)
        return cls(
            config.urdf, config.joint_names, width, height, wrist_link=wrist_link, R_robot_human=R_robot_human,
            side=config.hand, held=config.held, params=config.sim, **options,
        )  # fmt: skip

    def look_from(self, R_cam_wrist: np.ndarray | None) -> None:
        """See the robot hand as a camera with the human wrist axes ``R_cam_wrist`` (3, 3) sees the human hand
        (None: ``DEFAULT_R_CAM_WRIST``); later renders use this view."""
        R_cam_wrist = DEFAULT_R_CAM_WRIST if R_cam_wrist is None else np.asarray(R_cam_wrist, dtype=float)
        R_base_cam = self.R_base_human @ R_cam_wrist.T
        right, down, forward = R_base_cam.T
        # frame the hand's box at q = 0 as this camera sees it: centred, the larger side filling the picture
        p_cam = self._corners @ R_base_cam
        lo, hi = p_cam.min(axis=0), p_cam.max(axis=0)
        half = max(0.5 * (hi[1] - lo[1]), 0.5 * (hi[0] - lo[0]) * self.height / self.width)
        distance = MARGIN * half / math.tan(math.radians(FOV_DEG) / 2) + 0.5 * (hi[2] - lo[2])
        target = R_base_cam @ (0.5 * (lo + hi))
        eye = target - distance * forward
        client = self.hand.client
        self.view = pb.computeViewMatrix(eye.tolist(), target.tolist(), (-down).tolist(), physicsClientId=client)
        # a light above and to the left of the camera, moving with it
        self._light = (target + distance * (-forward - 0.8 * down - 0.5 * right)).tolist()
        self._light_distance = 2.0 * distance

    def background(self) -> np.ndarray:
        """(H, W, 3) uint8: the picture with no hand in it."""
        return self._downsample(self._background)

    def render(self, q: np.ndarray) -> np.ndarray:
        """q (N,) → (H, W, 3) uint8 RGB."""
        self.hand.reset(q)
        s = self.supersample
        w, h = self.width * s, self.height * s
        _, _, rgba, _, seg = pb.getCameraImage(
            w, h, self.view, self.projection, lightDirection=self._light, lightDistance=self._light_distance,
            shadow=0, renderer=pb.ER_TINY_RENDERER, physicsClientId=self.hand.client, **LIGHT,
        )  # fmt: skip
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[..., :3]
        empty = (np.asarray(seg).reshape(h, w) < 0)[..., None]
        return self._downsample(np.where(empty, self._background, rgb))

    def _downsample(self, rgb: np.ndarray) -> np.ndarray:
        """(H·s, W·s, 3) uint8 → (H, W, 3) uint8, each pixel the mean of its s × s block."""
        s = self.supersample
        if s == 1:
            return np.array(rgb)  # a copy: the background must not be handed out to be drawn on
        total = np.zeros((self.height, self.width, 3), np.uint16)
        for i in range(s):  # strided adds: numpy's sum over a reshaped block is ten times slower
            for j in range(s):
                total += rgb[i::s, j::s]
        return ((total + s * s // 2) // (s * s)).astype(np.uint8)

    def render_all(self, qpos: Iterable[np.ndarray]) -> Iterable[np.ndarray]:
        for q in qpos:
            yield self.render(q)

    def close(self) -> None:
        self.hand.close()

    def __enter__(self) -> HandRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def camera_R_wrist(
    p_image: np.ndarray, image_size: tuple[int, int], side: Literal["right", "left"]
) -> np.ndarray | None:
    """MediaPipe image landmarks (21, 3) of one frame (x, y in [0, 1], z relative depth) → the wrist frame's
    axes in the camera's frame (3, 3), or None where wrist and knuckles span no palm."""
    try:
        return estimate_R_world_wrist(image_to_metric(np.asarray(p_image, float)[None], image_size), side)[0]
    except InvalidInput:
        return None


class ViewFollower:
    """The camera's view of the wrist, smoothed over frames: each frame moves the view ``1 − exp(−1/(fps·τ))``
    of the rotation toward the newest estimate, a first-order low-pass on SO(3) with time constant τ
    (``time_constant_s``). Image depth is the keypoints' noisiest axis; unsmoothed, the view shakes."""

    def __init__(self, side: Literal["right", "left"], fps: float = 30.0, time_constant_s: float = 0.3):
        self.side = side
        self.alpha = 1.0 - math.exp(-1.0 / (max(fps, 1e-6) * time_constant_s)) if time_constant_s > 0 else 1.0
        self.R_cam_wrist: np.ndarray | None = None  # None until the first hand: the renderer's default view

    def update(self, p_image: np.ndarray | None, image_size: tuple[int, int]) -> np.ndarray | None:
        """One frame's landmarks (21, 3) or None (no hand: the view holds) → the view to render it with."""
        R_new = None if p_image is None else camera_R_wrist(p_image, image_size, self.side)
        if R_new is not None:
            if self.R_cam_wrist is None:
                self.R_cam_wrist = R_new
            else:
                now = Rotation.from_matrix(self.R_cam_wrist)
                step = Rotation.from_rotvec(self.alpha * (now.inv() * Rotation.from_matrix(R_new)).as_rotvec())
                self.R_cam_wrist = (now * step).as_matrix()
        return self.R_cam_wrist


class SideBySideWriter:
    """An MP4 of the camera frame with the detected keypoints drawn, beside the robot hand's render, seen
    from the direction the camera sees the human hand (``ViewFollower`` on the keypoints)."""

    def __init__(self, path: str | Path, renderer: HandRenderer, fps: float, height: int = 480):
        import cv2  # only the video paths need OpenCV

        self._cv2 = cv2
        self.path, self.renderer, self.fps, self.height = Path(path), renderer, fps or 30.0, height
        self.follower = ViewFollower(renderer.side, self.fps)
        self._writer = None

    def compose(self, rgb: np.ndarray, p_image: np.ndarray | None, q: np.ndarray | None) -> np.ndarray:
        """rgb (H, W, 3) frame; p_image (21, 3) normalised keypoints or None; q (N,) the command or None →
        the side-by-side picture (height × (scaled width + height) × 3) uint8 RGB."""
        cv2 = self._cv2
        h, w = rgb.shape[:2]
        frame = cv2.resize(rgb, (2 * max(1, round(w * self.height / h / 2)), self.height))  # codecs want even sizes
        if p_image is not None:
            px = (p_image[:, :2] * [frame.shape[1], frame.shape[0]]).round().astype(int)
            for a, b in BONES:
                cv2.line(frame, tuple(px[a]), tuple(px[b]), (0, 200, 0), 2, cv2.LINE_AA)
            for p in px:
                cv2.circle(frame, tuple(p), 3, (220, 0, 0), -1, cv2.LINE_AA)
        self.renderer.look_from(self.follower.update(p_image, (w, h)))
        robot = self.renderer.render(q) if q is not None and np.isfinite(q).all() else self.renderer.background()
        robot = cv2.resize(robot, (self.height, self.height), interpolation=cv2.INTER_AREA)
        return np.hstack([frame, robot])

    def write(self, rgb: np.ndarray, p_image: np.ndarray | None, q: np.ndarray | None) -> None:
        """Append ``compose(rgb, p_image, q)`` to the video."""
        cv2 = self._cv2
        side = self.compose(rgb, p_image, q)
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fourcc = cv2.VideoWriter.fourcc(*"mp4v")
            self._writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, (side.shape[1], side.shape[0]))
        self._writer.write(cv2.cvtColor(side, cv2.COLOR_RGB2BGR))

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
