"""The work behind the routes and the WebSocket: image → hand → joints. CPU-bound; callers run it in a thread.

Stateless calls are cold-started and independent (the batch path); a stream's calls are solved in order on
its warm start and filter (``handretarget.stream.Stream``).
"""

from __future__ import annotations

import numpy as np

from handretarget.human.keypoints import as_keypoints
from handretarget.result import BatchResult, RetargetResult
from handretarget.server.detectors import Detectors
from handretarget.server.errors import PayloadTooLarge
from handretarget.server.registry import RobotRegistry
from handretarget.stream import Seen, Stream, look
from handretarget.vision.images import declared_size, decode_image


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
) -> RetargetResult | BatchResult:
    """keypoints: (21, 3) → one result, (T, 21, 3) → a batch; T hands on a stream are solved in order, and
    written to the stream's recording, if it has one, before this returns (and shown in the viewer)."""
    p, single = as_keypoints(keypoints)  # (T, 21, 3), finite
    if max_frames is not None and p.shape[0] > max_frames:
        raise PayloadTooLarge(f"keypoints: {p.shape[0]} hands in one request; at most {max_frames}")
    b = _retarget(robots, stream, robot, p, frame=frame, landmarks=landmarks, image_size=image_size,
                  t=t if single else None, seq=seq)  # t is one hand's time: T hands in one request have none
    return b.frame(0) if single else b


def _retarget(robots: RobotRegistry, stream: Stream | None, robot: str, p: np.ndarray, *, frame: str,
              landmarks: str, image_size, t: float | None, seq: int | None) -> BatchResult:  # fmt: skip
    """p (T, 21, 3), finite → T answers: a cold batch solve, or in order on the stream."""
    size = None if image_size is None else tuple(image_size)
    if stream is None:
        return robots.get(robot).retarget_batch(p, frame=frame, landmarks=landmarks, image_size=size)
    return BatchResult.stack(stream.solve_many(robot, list(p), frame=frame, landmarks=landmarks, image_size=size,
                                               t=t, seq=seq))  # fmt: skip


def read_image(data: bytes, max_pixels: int, min_side: int) -> tuple[np.ndarray, tuple[int, int]]:
    """Encoded bytes → ((H', W', 3) uint8 RGB, maybe at reduced scale; the image's own (W, H)), or InvalidImage.

    A JPEG is decoded at the smallest 1/2^k scale keeping ``min_side`` pixels on its shorter side
    (``Settings.decode_min_side``, ``decode_image``)."""
    rgb = decode_image(data, max_pixels, min_side=min_side)
    return rgb, declared_size(data) or (rgb.shape[1], rgb.shape[0])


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
) -> Seen:
    """One encoded image → the hand in it and the robot's command, or why there is none (not an error). On a
    stream with a recording the frame, image included, is written before this returns."""
    rgb, size = read_image(data, max_pixels, decode_min_side)
    if stream is not None:
        return stream.see(robot, rgb, image=lambda: data, size=size, t=t, seq=seq)
    with detectors.borrowed(mirrored=mirrored) as detector:  # cold: the batch path, as POST /v1/retarget
        return look(detector, rgb, size, robot, robots.get(robot).config.hand,
                    lambda p: robots.get(robot).retarget_batch(p[None]).frame(0))  # fmt: skip
