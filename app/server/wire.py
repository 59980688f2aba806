"""The library's results as the service writes them, once for HTTP and the WebSocket alike: a command's
fields (``command``), a frame's (``frame``: the hand seen, the command or why there is none)."""

from __future__ import annotations

import math

import numpy as np

from handretarget.result import BatchResult, RetargetResult
from handretarget.stream import Seen
from handretarget.vision.detector import Detection


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def command(robot: str, joint_names: list[str], result: RetargetResult | BatchResult | None) -> dict:
    """robot, joint_names and the command: one frame's (N,) and scalars, T frames' (T, N) and (T,) lists, or
    nulls without one; a cost that is not finite is null."""
    body: dict = {"robot": robot, "joint_names": list(joint_names)}
    if result is None:
        return body | {"qpos": None, "cost": None, "converged": None, "iterations": None}
    if isinstance(result, BatchResult):
        return body | {"qpos": np.asarray(result.qpos).tolist(), "cost": [_finite(c) for c in result.cost],
                       "converged": [bool(c) for c in result.converged],
                       "iterations": [int(i) for i in result.iterations]}  # fmt: skip
    return body | {"qpos": np.asarray(result.qpos).tolist(), "cost": _finite(result.cost),
                   "converged": bool(result.converged), "iterations": int(result.iterations)}  # fmt: skip


def hand(d: Detection) -> dict:
    """Keypoints rounded to 6 decimals (1 µm in metres; MediaPipe's own noise is millimetres): about half the
    JSON of full float reprs, and less time to write per frame."""
    return {
        "handedness": d.handedness,
        "score": float(d.score),
        "keypoints": np.round(d.p_world, 6).tolist(),
        "keypoints_image": np.round(d.p_image, 6).tolist(),
        "image_size": [int(d.image_size[0]), int(d.image_size[1])],
    }


def frame(robot: str, joint_names: list[str], seen: Seen) -> dict:
    """An image's answer: ``command``'s fields, the hand seen (null where none, or not finite) and the reason
    there is no command."""
    d = seen.detection
    usable = d is not None and bool(np.isfinite(d.p_world).all() and np.isfinite(d.p_image).all())
    return command(robot, joint_names, seen.result) | {
        "hand": hand(d) if usable and d is not None else None, "reason": seen.reason,
    }  # fmt: skip
