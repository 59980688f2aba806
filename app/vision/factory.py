"""Detector by name, so callers (the server, the CLI) never import a model library themselves."""

from __future__ import annotations

import importlib
import inspect

from handretarget.errors import InvalidInput
from handretarget.vision.detector import HandDetector

# kind → (module, class); the module is imported only when that kind is asked for (mediapipe takes ~1 s).
_KINDS = {"mediapipe": ("handretarget.vision.mediapipe_hands", "MediaPipeHands")}


def detector_kinds() -> list[str]:
    return sorted(_KINDS)


def make_detector(kind: str = "mediapipe", **options) -> HandDetector:
    """A new detector (one per stream: it may track); ``options`` go to its constructor (for ``mediapipe``:
    static_image_mode, mirrored, model_complexity, min_detection_confidence, min_tracking_confidence)."""
    if kind not in _KINDS:
        raise InvalidInput(f"detector: {kind!r} is not one of {detector_kinds()}")
    module, name = _KINDS[kind]
    cls = getattr(importlib.import_module(module), name)
    known = [p for p in inspect.signature(cls.__init__).parameters if p != "self"]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise InvalidInput(f"detector {kind!r}: unknown option(s) {unknown}; known: {known}")
    return cls(**options)
