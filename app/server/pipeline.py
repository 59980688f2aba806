"""The work behind the routes and the WebSocket: image → hand → joints. CPU-bound; callers run it in a thread.

Stateless calls are cold-started and independent (the batch path); a stream's calls are solved in order on
its warm start and filter (``handretarget.stream.Stream``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.keypoints import as_keypoints
from handretarget.retarget.base import RetargetResult
from handretarget.server.detectors import Detectors
from handretarget.server.errors import PayloadTooLarge
from handretarget.server.registry import RobotRegistry
from handretarget.stream import Seen, Stream, no_command_reason
from handretarget.stream.seen import unsolvable_reason
from handretarget.vision.detector import Detection
from handretarget.vision.images import declared_size, decode_image


@dataclass(frozen=True)
class Joints:
    """One hand's answer."""

    robot: str
    joint_names: list[str]
    qpos: list[float]  # (N,) rad
    cost: float | None  # None where not finite
    converged: bool
    iterations: int


@dataclass(frozen=True)
class JointsBatch:
    """T hands' answers: each field a list over the hands, in order."""

    robot: str
    joint_names: list[str]
    qpos: list[list[float]]  # (T, N) rad
    cost: list[float | None]
    converged: list[bool]
    iterations: list[int]

    def first(self) -> Joints:
        return Joints(self.robot, self.joint_names, self.qpos[0], self.cost[0], self.converged[0], self.iterations[0])


@dataclass(frozen=True)
class FrameResult:
    robot: str
    joint_names: list[str]
    hand: dict | None  # schemas.HandOut's fields
    reason: str | None  # why there are no joints
    joints: Joints | None

    def answer_fields(self) -> dict:
        """The fields an answer to a frame carries, HTTP and WebSocket alike (joint fields None without joints)."""
        j = self.joints
        return {
            "robot": self.robot,
            "hand": self.hand,
            "reason": self.reason,
            "joint_names": self.joint_names,
            "qpos": None if j is None else j.qpos,
            "cost": None if j is None else j.cost,
            "converged": None if j is None else j.converged,
            "iterations": None if j is None else j.iterations,
        }


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def retarget_keypoints(
    robots: RobotRegistry,
    stream: Stream | None,
    robot: str,
    keypoints,
    *,
    frame: str = "world",
    landmarks: str = "world",
    image_size=None,
    t: float | None = None,
    seq: int | None = None,
    max_frames: int | None = None,
) -> Joints | JointsBatch:
    """keypoints: (21, 3) or (T, 21, 3) → joints shaped alike; T hands on a stream are solved in order, and
    written to the stream's recording, if it has one, before this returns (and shown in the viewer)."""
    p, single = as_keypoints(keypoints)  # (T, 21, 3), finite
    if max_frames is not None and p.shape[0] > max_frames:
        raise PayloadTooLarge(f"keypoints: {p.shape[0]} hands in one request; at most {max_frames}")
    b = _retarget(robots, stream, robot, p, frame=frame, landmarks=landmarks, image_size=image_size, t=t, seq=seq)
    return b.first() if single else b


def retarget_hand(
    robots: RobotRegistry,
    stream: Stream | None,
    robot: str,
    keypoints,
    *,
    frame: str = "world",
    landmarks: str = "world",
    image_size=None,
    t: float | None = None,
    seq: int | None = None,
) -> Joints:
    """``retarget_keypoints`` of one hand (21, 3); T hands are refused before anything is solved."""
    p, single = as_keypoints(keypoints)
    if not single:
        raise InvalidInput(f"keypoints: one hand (21, 3), got {p.shape}")
    return _retarget(robots, stream, robot, p, frame=frame, landmarks=landmarks, image_size=image_size, t=t,
                     seq=seq).first()  # fmt: skip


def _retarget(robots: RobotRegistry, stream: Stream | None, robot: str, p: np.ndarray, *, frame: str,
              landmarks: str, image_size, t: float | None, seq: int | None) -> JointsBatch:  # fmt: skip
    """p (T, 21, 3), finite → T answers: a cold batch solve, or in order on the stream."""
    r = robots.get(robot)
    size = None if image_size is None else tuple(image_size)
    if stream is None:
        b = r.retarget_batch(p, frame=frame, landmarks=landmarks, image_size=size)
        qpos, costs, converged, iterations = b.qpos, list(b.cost), list(b.converged), list(b.iterations)
    else:
        out = stream.solve_many(robot, list(p), frame=frame, landmarks=landmarks, image_size=size, t=t, seq=seq)
        qpos = np.stack([o.qpos for o in out])
        costs, converged, iterations = [o.cost for o in out], [o.converged for o in out], [o.iterations for o in out]
    return JointsBatch(robot, r.joint_names, qpos.tolist(), [_finite(c) for c in costs],
                       [bool(c) for c in converged], [int(i) for i in iterations])  # fmt: skip


def read_image(data: bytes, max_pixels: int, min_side: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Encoded bytes → ((H', W', 3) uint8 RGB, maybe at reduced scale; the image's own (W, H)), or InvalidImage.

    A JPEG is decoded at the smallest 1/2^k scale keeping ``min_side`` pixels on its shorter side
    (``Settings.decode_min_side``, ``decode_image``)."""
    rgb = decode_image(data, max_pixels, min_side=min_side)
    return rgb, declared_size(data) or (rgb.shape[1], rgb.shape[0])


def hand_out(d: Detection) -> dict:
    """Keypoints rounded to 6 decimals (1 µm in metres; MediaPipe's own noise is millimetres): about half the
    JSON of full float reprs, and less time to write per frame."""
    return {
        "handedness": d.handedness,
        "score": float(d.score),
        "keypoints": np.round(d.p_world, 6).tolist(),
        "keypoints_image": np.round(d.p_image, 6).tolist(),
        "image_size": [int(d.image_size[0]), int(d.image_size[1])],
    }


def joints(robots: RobotRegistry, robot: str, res: RetargetResult) -> Joints:
    """One streamed answer as the service's ``Joints``."""
    return Joints(robot, robots.get(robot).joint_names, res.qpos.tolist(), _finite(res.cost), bool(res.converged),
                  int(res.iterations))  # fmt: skip


def frame_result(robots: RobotRegistry, robot: str, detection: Detection | None, reason: str | None,
                 answer: Joints | None) -> FrameResult:  # fmt: skip
    usable = detection is not None and np.isfinite(detection.p_world).all() and np.isfinite(detection.p_image).all()
    hand = hand_out(detection) if usable and detection is not None else None
    return FrameResult(robot, robots.get(robot).joint_names, hand, reason, answer)


def _seen_result(robots: RobotRegistry, robot: str, seen: Seen) -> FrameResult:
    answer = None if seen.result is None else joints(robots, robot, seen.result)
    return frame_result(robots, robot, seen.detection, seen.reason, answer)


def process_frame(
    data: bytes,
    *,
    robots: RobotRegistry,
    detectors: Detectors,
    stream: Stream | None,
    robot: str,
    max_pixels: int,
    decode_min_side: int,
    mirrored: bool = False,
    t: float | None = None,
    seq: int | None = None,
) -> FrameResult:
    """One encoded image → the hand in it and the robot's joints; no hand is an answer, not an error. On a
    stream with a recording the frame, image included, is written before this returns."""
    rgb, size = read_image(data, max_pixels, decode_min_side)
    if stream is not None:
        return _seen_result(robots, robot, stream.see(robot, rgb, image=lambda: data, size=size, t=t, seq=seq))
    with detectors.borrowed(mirrored=mirrored) as detector:
        found = detector.detect(rgb)
    detection = None if found is None else replace(found, image_size=size)  # the image's own size
    reason = no_command_reason(detection, robot, robots.get(robot).config.hand)
    answer = None
    if reason is None and detection is not None:
        try:
            answer = retarget_hand(robots, None, robot, detection.p_world)
        except InvalidInput as exc:
            reason = unsolvable_reason(exc)
    return frame_result(robots, robot, detection, reason, answer)
