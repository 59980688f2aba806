"""MediaPipe Hands (the legacy ``solutions`` API, models inside the 0.10.21 wheel) behind ``HandDetector``.

Handedness and mirroring: MediaPipe assumes a mirrored selfie view, so on an ordinary (non-mirrored) camera
it names a right hand "Left" — on the shared recording, in every frame. Hence:

- ``mirrored=False`` (a normal camera): the geometry is already the physical hand's; MediaPipe's label is
  swapped ("Left" → "right").
- ``mirrored=True`` (the image was flipped left–right, as selfie views are): the label is kept, and the
  geometry is flipped back to the physical hand: ``p_image`` x → 1 − x, ``p_world`` x → −x.

Either way a right hand comes out with right-hand geometry, which the human wrist frame relies on
(``handretarget.human.wrist_frame``: a mirror image cannot be rotated onto a right hand).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from handretarget.errors import InvalidImage, InvalidInput
from handretarget.vision.detector import Detection, HandDetector

# The landmark models by name → MediaPipe's ``model_complexity``: lite is faster and less accurate
# (docs/benchmarks.md, "Camera and keypoint latency").
MODELS = {"full": 1, "lite": 0}
DEFAULT_MODEL = "full"

_SWAP: dict[str, Literal["right", "left"]] = {"Left": "right", "Right": "left"}
_KEEP: dict[str, Literal["right", "left"]] = {"Left": "left", "Right": "right"}


def _landmarks(landmark_list) -> np.ndarray:
    """A MediaPipe landmark list → (21, 3) float64."""
    return np.array([(lm.x, lm.y, lm.z) for lm in landmark_list.landmark], dtype=np.float64)


def unknown_model(model: str) -> str | None:
    """Why ``model`` is not a landmark model's name (``MODELS``), or None when it is one."""
    return None if model in MODELS else f"{model!r} is not one of {list(MODELS)}"


def model_complexity(model: str) -> int:
    """A landmark model's name (``MODELS``) → the ``model_complexity`` option of ``MediaPipeHands``."""
    if why := unknown_model(model):
        raise InvalidInput(f"detector model: {why}")
    return MODELS[model]


def check_image(image_rgb) -> np.ndarray:
    """(H, W, 3) uint8 or InvalidImage naming what is wrong; returned C-contiguous (MediaPipe copies from it)."""
    if not isinstance(image_rgb, np.ndarray):
        raise InvalidImage(f"image: expected a numpy array, got {type(image_rgb).__name__}")
    if image_rgb.dtype != np.uint8:
        raise InvalidImage(f"image: expected dtype uint8, got {image_rgb.dtype}")
    if image_rgb.ndim != 3 or image_rgb.shape[2] != 3:
        raise InvalidImage(f"image: expected shape (H, W, 3) RGB, got {image_rgb.shape}")
    if image_rgb.shape[0] == 0 or image_rgb.shape[1] == 0:
        raise InvalidImage(f"image: empty, shape {image_rgb.shape}")
    return np.ascontiguousarray(image_rgb)


class MediaPipeHands(HandDetector):
    """One hand per image. ``static_image_mode=False`` tracks between frames (a stream: after the first
    detection only the cheaper landmark model runs); True detects afresh in every image (unrelated photos).

    Each instance owns its ``Hands`` graph, whose tracking state belongs to one stream; building one takes
    ~100 ms, so make one per stream, not per frame.
    """

    def __init__(
        self,
        *,
        static_image_mode: bool = False,
        mirrored: bool = False,
        model_complexity: int = 1,
        min_detection_confidence: float = 0.5,
        min_tracking_confidence: float = 0.5,
    ):
        super().__init__(mirrored=mirrored)
        if model_complexity not in MODELS.values():
            raise InvalidInput(f"model_complexity: {model_complexity!r} is not one of {sorted(MODELS.values())}")
        for name, value in (
            ("min_detection_confidence", min_detection_confidence),
            ("min_tracking_confidence", min_tracking_confidence),
        ):
            if not 0.0 <= value <= 1.0:
                raise InvalidInput(f"{name}: must be within [0, 1], got {value!r}")
        import mediapipe as mp  # here, not at import time: loading it takes a second and most callers need no model

        self._hands = mp.solutions.hands.Hands(
            static_image_mode=static_image_mode,
            max_num_hands=1,
            model_complexity=model_complexity,
            min_detection_confidence=min_detection_confidence,
            min_tracking_confidence=min_tracking_confidence,
        )

    def detect(self, image_rgb: np.ndarray) -> Detection | None:
        image_rgb = check_image(image_rgb)
        if self._hands is None:
            raise RuntimeError("MediaPipeHands: detect() after close()")
        result = self._hands.process(image_rgb)
        if not result.multi_hand_landmarks or not result.multi_hand_world_landmarks:
            return None
        label = result.multi_handedness[0].classification[0]
        p_image = _landmarks(result.multi_hand_landmarks[0])
        p_world = _landmarks(result.multi_hand_world_landmarks[0])
        if self.mirrored:
            p_image[:, 0] = 1.0 - p_image[:, 0]
            p_world[:, 0] = -p_world[:, 0]
        handedness = (_KEEP if self.mirrored else _SWAP)[label.label]
        height, width = image_rgb.shape[:2]
        return Detection(
            p_world=p_world,
            p_image=p_image,
            handedness=handedness,
            score=float(label.score),
            image_size=(width, height),
        )

    def close(self) -> None:
        if self._hands is not None:
            self._hands.close()
            self._hands = None
