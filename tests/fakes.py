"""Stand-ins shared by tests of different packages."""

from __future__ import annotations

import numpy as np

from handretarget.vision.detector import Detection, HandDetector


class NoHand(HandDetector):
    """A detector that never finds a hand: for tests of what reaches a detector, not of what it finds."""

    def detect(self, image_rgb: np.ndarray) -> Detection | None:
        return None

    def close(self) -> None:
        pass
