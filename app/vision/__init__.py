"""Images → hand keypoints. ``make_detector`` builds a detector by name; model libraries load only then."""

from handretarget.vision.detector import Detection, HandDetector
from handretarget.vision.factory import detector_kinds, make_detector

__all__ = ["Detection", "HandDetector", "detector_kinds", "make_detector"]
