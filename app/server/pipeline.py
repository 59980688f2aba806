"""The work behind the routes and the WebSocket: image → hand → joints. CPU-bound; callers run it in a thread.

Stateless calls are cold-started and independent (the batch path); a stream's calls are solved in order on
its warm start and filter, under its lock.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.keypoints import as_keypoints
from handretarget.record import HumanInput
from handretarget.record.build import hand_frame, image_frame, keypoint_frames
from handretarget.retarget.base import RetargetResult
from handretarget.server.detectors import Detectors
from handretarget.server.errors import PayloadTooLarge
from handretarget.server.registry import RobotRegistry
from handretarget.server.sessions import StreamState
from handretarget.vision.detector import Detection
from handretarget.vision.images import declared_size, decode_image

NO_HAND = "no hand detected"


@dataclass(frozen=True)
class Joints:
    robot: str
    joint_names: list[str]
    qpos: list  # (N,) or (T, N) rad
    cost: float | None | list[float | None]
    converged: bool | list[bool]
    iterations: int | list[int]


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
    stream: StreamState | None,
    robot: str,
    keypoints,
    *,
    frame: str = "world",
    landmarks: str = "world",
    image_size=None,
    t: float | None = None,
    seq: int | None = None,
    max_frames: int | None = None,
) -> Joints:
    """keypoints: (21, 3) or (T, 21, 3) → joints shaped alike; T hands on a stream are solved in order, and
    written to the stream's recording, if it has one, before this returns (and shown in the viewer)."""
    p, single = as_keypoints(keypoints)  # (T, 21, 3), finite
    if max_frames is not None and p.shape[0] > max_frames:
        raise PayloadTooLarge(f"keypoints: {p.shape[0]} hands in one request; at most {max_frames}")
    r = robots.get(robot)
    size = None if image_size is None else tuple(image_size)
    kw = {"frame": frame, "landmarks": landmarks, "image_size": size}
    if stream is None:
        b = r.retarget_batch(p, **kw)
        qpos, cost, converged, iterations = b.qpos, b.cost, b.converged, b.iterations
    else:
        t_each = t if single else None
        with stream.lock:
            rs = stream.robot(robot)
            out, ms = [], []
            for k in p:
                start = time.perf_counter()
                out.append(rs.step(k, t=t_each, **kw))
                ms.append((time.perf_counter() - start) * 1e3)
            stream.publish(robot, lambda: keypoint_frames(p, out, ms, t=t_each, seq=seq, **kw))
        qpos = np.stack([o.qpos for o in out])
        cost, converged, iterations = ([getattr(o, f) for o in out] for f in ("cost", "converged", "iterations"))
    cost = [_finite(c) for c in cost]
    converged, iterations = [bool(c) for c in converged], [int(i) for i in iterations]
    if single:
        return Joints(robot, r.joint_names, qpos[0].tolist(), cost[0], converged[0], iterations[0])
    return Joints(robot, r.joint_names, qpos.tolist(), cost, converged, iterations)


def solve_on_stream(
    stream: StreamState, robot: str, hand, human: HumanInput, *, t: float | None = None, seq: int | None = None
) -> RetargetResult:
    """One hand (a one-frame HandState, or keypoints) on the stream's warm start and filter; written to the
    stream's recording, if it has one, with ``human`` as its input, before this returns."""
    with stream.lock:
        start = time.perf_counter()
        res = stream.robot(robot).step(hand, t=t)
        ms = (time.perf_counter() - start) * 1e3
        stream.publish(robot, lambda: [hand_frame(human, res, ms, t=t, seq=seq)])
    return res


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


def _frame_result(robots: RobotRegistry, robot: str, detection: Detection | None, solve) -> FrameResult:
    names = robots.get(robot).joint_names
    if detection is None:
        return FrameResult(robot, names, None, NO_HAND, None)
    if not (np.isfinite(detection.p_world).all() and np.isfinite(detection.p_image).all()):
        return FrameResult(robot, names, None, "the detector returned non-finite keypoints", None)
    hand = hand_out(detection)
    follows = robots.get(robot).config.hand
    if detection.handedness != follows:  # a mirror image cannot be rotated onto the other hand's wrist frame
        return FrameResult(robot, names, hand, f"a {detection.handedness} hand; {robot} follows a {follows} hand", None)
    try:
        joints = solve(detection.p_world)
    except InvalidInput as exc:  # a hand seen, but not one the retargeter can use (e.g. a degenerate palm)
        return FrameResult(robot, names, hand, f"the detected hand could not be retargeted: {exc}", None)
    return FrameResult(robot, names, hand, None, joints)


def process_frame(
    data: bytes,
    *,
    robots: RobotRegistry,
    detectors: Detectors,
    stream: StreamState | None,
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

    def detect(detector):  # report the image's own size, not the reduced decode's
        found = detector.detect(rgb)
        return None if found is None else replace(found, image_size=size)

    if stream is None:
        with detectors.borrowed(mirrored=mirrored) as detector:
            detection = detect(detector)
        return _frame_result(robots, robot, detection, lambda p: retarget_keypoints(robots, None, robot, p))
    with stream.lock:
        detection = detect(stream.detector())
        solve_ms = []

        def solve(p):
            start = time.perf_counter()
            res = stream.robot(robot).step(p, t=t)
            solve_ms.append((time.perf_counter() - start) * 1e3)
            names = robots.get(robot).joint_names
            return Joints(robot, names, res.qpos.tolist(), _finite(res.cost), bool(res.converged), int(res.iterations))

        result = _frame_result(robots, robot, detection, solve)
        ms = solve_ms[0] if solve_ms else None
        stream.publish(
            robot, lambda: [image_frame(data, size, detection, result.joints, ms, result.reason, t=t, seq=seq)]
        )
        return result
