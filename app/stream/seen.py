"""An image's outcome on a stream: the hand the detector saw and the robot's answer, or why there is none —
said here once for the service, the CLI and the recordings alike."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.retarget.base import RetargetResult
from handretarget.vision.detector import Detection, HandDetector

NO_HAND = "no hand detected"


@dataclass(frozen=True)
class Seen:
    detection: Detection | None  # None: no hand in the image
    result: RetargetResult | None  # None: no command, ``reason`` says why
    reason: str | None
    detect_ms: float
    solve_ms: float = math.nan  # NaN where nothing was solved


def no_command_reason(detection: Detection | None, robot: str, follows: str) -> str | None:
    """Why a detection cannot be retargeted for ``robot`` (a config following a ``follows`` hand), before any
    solve; None when it can."""
    if detection is None:
        return NO_HAND
    if not (np.isfinite(detection.p_world).all() and np.isfinite(detection.p_image).all()):
        return "the detector returned non-finite keypoints"
    if detection.handedness != follows:  # a mirror image cannot be rotated onto the other hand's wrist frame
        return f"a {detection.handedness} hand; {robot} follows a {follows} hand"
    return None


def look(detector: HandDetector, rgb: np.ndarray, size: tuple[int, int], robot: str, follows: str,
         solve: Callable[[np.ndarray], RetargetResult]) -> Seen:  # fmt: skip
    """One image through ``detector`` (its ``image_size`` the image's own ``size``), and ``solve`` of the world
    keypoints where the hand suits ``robot`` (which follows a ``follows`` hand): a command, or why not."""
    start = time.perf_counter()
    found = detector.detect(rgb)
    detect_ms = (time.perf_counter() - start) * 1e3
    detection = None if found is None else replace(found, image_size=size)
    reason, result, solve_ms = no_command_reason(detection, robot, follows), None, math.nan
    if reason is None and detection is not None:
        start = time.perf_counter()
        try:
            result = solve(detection.p_world)
            solve_ms = (time.perf_counter() - start) * 1e3
        except InvalidInput as exc:  # a hand seen, but not one the mapper can use (e.g. a degenerate palm)
            reason = f"the detected hand could not be retargeted: {exc}"
    return Seen(detection, result, reason, detect_ms, solve_ms)
