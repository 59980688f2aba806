"""Frame records from what the pipelines produce: keypoints and their answers, or a camera image, the hand
the detector saw in it and the answer (the server's streams and ``handretarget record`` write the same)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from handretarget.record.frame import FrameRecord, HumanInput, SolverStatus
from handretarget.result import RetargetResult
from handretarget.vision.detector import Detection


def solver_status(answer: RetargetResult, ms: float) -> SolverStatus:
    cost = None if answer.cost is None or not math.isfinite(answer.cost) else float(answer.cost)
    return SolverStatus(converged=bool(answer.converged), cost=cost, iterations=int(answer.iterations), ms=ms)


def hand_frame(human: HumanInput, answer: RetargetResult, solve_ms: float, *, t: float | None,
               seq: int | None) -> FrameRecord:  # fmt: skip
    """A hand given other than as an image (keypoints, joint angles, fingertip poses) and its answer."""
    qpos = np.asarray(answer.qpos, dtype=np.float64)
    return FrameRecord(timestamp=time.time(), t=t, client_seq=seq, human=human, qpos=qpos,
                       solver=solver_status(answer, solve_ms))  # fmt: skip


def keypoint_frames(
    keypoints: np.ndarray,
    answers: Sequence[RetargetResult],
    solve_ms: Sequence[float],
    *,
    frame: str,
    landmarks: str,
    image_size,
    t: float | None,
    seq: int | None,
) -> list[FrameRecord]:
    """keypoints (T, 21, 3) as given (in ``frame``, or normalised image landmarks) and their answers."""
    kind = "image" if landmarks == "image" else frame
    size = None if image_size is None else tuple(image_size)
    return [
        replace(hand_frame(HumanInput(kind="keypoints", values=p, frame=kind), a, ms, t=t, seq=seq), image_size=size)
        for p, a, ms in zip(keypoints, answers, solve_ms, strict=True)
    ]


def image_frame(
    data: bytes,
    image_size: tuple[int, int],
    detection: Detection | None,
    answer: RetargetResult | None,
    solve_ms: float | None,
    reason: str | None,
    *,
    t: float | None,
    seq: int | None,
) -> FrameRecord:
    """An image as received, the hand the detector saw in it (metric keypoints: the retargeter's input) and
    the command, or the reason there is none."""
    human = None
    if detection is not None and np.isfinite(detection.p_world).all():
        human = HumanInput(kind="keypoints", values=detection.p_world, frame="world")
    return FrameRecord(
        timestamp=time.time(), t=t, client_seq=seq, image=data, image_size=(image_size[0], image_size[1]), human=human,
        qpos=None if answer is None else np.asarray(answer.qpos, dtype=np.float64),
        solver=None if answer is None or solve_ms is None else solver_status(answer, solve_ms), reason=reason,
    )  # fmt: skip
