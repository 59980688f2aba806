"""What a hand detector gives the rest of the package, whichever model runs underneath.

Callers use only ``HandDetector`` and ``Detection``; MediaPipe Hands is one implementation
(``handretarget.vision.mediapipe_hands``), and another (say the Tasks API with a model file in ``models/``) is another
subclass, not a change to callers.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal

import numpy as np


@dataclass(frozen=True)
class Detection:
    """One hand in one image, already corrected for a mirrored camera (see ``mirrored`` below)."""

    p_world: np.ndarray  # (21, 3) metres, MediaPipe order; camera axes (x right, y down, z away), origin near the hand
    p_image: np.ndarray  # (21, 3) x, y normalised by width and height (0..1), z relative (MediaPipe's scale)
    handedness: Literal["right", "left"]  # the physical hand
    score: float  # handedness/detection confidence, 0..1
    image_size: tuple[int, int]  # (width, height) pixels


class HandDetector(ABC):
    """Image → at most one hand. One instance per stream: implementations may track between frames.

    ``mirrored``: True when the images are a selfie view flipped left–right. Detections are reported for the
    physical hand: a mirrored image is flipped back, so a right hand always has right-hand geometry.
    """

    def __init__(self, *, mirrored: bool = False):
        self.mirrored = mirrored

    @abstractmethod
    def detect(self, image_rgb: np.ndarray) -> Detection | None:
        """image_rgb: (H, W, 3) uint8 RGB. None when no hand is found."""

    @abstractmethod
    def close(self) -> None:
        """Release the model's resources; the detector is unusable afterwards."""

    def __enter__(self) -> HandDetector:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
