"""An image's outcome on a stream: the hand the detector saw and the robot's answer, or why there is none —
said here once for the service, the CLI and the recordings alike."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from handretarget.retarget.base import RetargetResult
from handretarget.vision.detector import Detection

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


def unsolvable_reason(exc: Exception) -> str:
    """A hand seen, but not one the mapper can use (e.g. a degenerate palm)."""
    return f"the detected hand could not be retargeted: {exc}"
