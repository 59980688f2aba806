"""One recorded frame: what came in (the camera image, the human hand), what went out (the robot command),
and how the solve went. The writer takes a ``FrameRecord``; the reader gives back a ``StoredFrame``, the same
fields with the frame's place in the recording.

Arrays are float64 and come back bit for bit as written.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handretarget.human.state import InputKind


@dataclass(frozen=True, kw_only=True)
class HumanInput:
    """The human hand as the server was given it, or as the detector saw it in the frame's image."""

    kind: InputKind  # human.state.INPUT_KINDS: what the input measured, under one name each
    values: np.ndarray  # float64: keypoints (21, 3) m; joint_angles (20,) rad; exo_poses (3, 4, 4) or (3, 7)
    frame: str | None = None  # keypoints: world | wrist | image (normalised, see image_size); poses: world


@dataclass(frozen=True, kw_only=True)
class SolverStatus:
    converged: bool
    cost: float | None  # None where the objective was not finite
    iterations: int
    ms: float  # the solve alone, not detection or I/O


@dataclass(frozen=True, kw_only=True)
class FrameRecord:
    timestamp: float  # s since the epoch, server clock, when the frame was solved
    t: float | None = None  # the client's timestamp, as sent
    client_seq: int | None = None  # the client's seq, as sent; the store numbers frames itself
    image: bytes | None = None  # the encoded image exactly as received (JPEG/PNG); None for non-camera input
    image_size: tuple[int, int] | None = None  # (width, height) of the image, or of image landmarks
    human: HumanInput | None = None  # None: no hand in the image
    qpos: np.ndarray | None = None  # (N,) rad, the command answered; None: no command, ``reason`` says why
    solver: SolverStatus | None = None
    reason: str | None = None
    check: dict | None = None  # the PyBullet check of this frame's command, when one ran (a JSON object)


@dataclass(frozen=True, kw_only=True)
class StoredFrame(FrameRecord):
    episode: int
    seq: int  # 0, 1, ... within the episode, in the order written
