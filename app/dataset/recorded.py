"""A tracked video frame as a recording keeps it (``handretarget record``, ``live`` and ``dataset --format
lerobot``): its JPEG, the hand, the command and the solver's status, or why there is no command."""

from __future__ import annotations

import cv2

from handretarget.dataset.trajectory import Tracked
from handretarget.errors import InvalidInput
from handretarget.record import FrameRecord
from handretarget.record.build import image_frame
from handretarget.retarget.mappers import Mapper

JPEG_QUALITY = 90  # what a camera streaming to the server would typically send


def frame_record(f: Tracked, r: Mapper, fps: float) -> FrameRecord:
    """One tracked video frame as the store keeps it: its JPEG, the hand, the command and the solver's status."""
    ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise InvalidInput(f"frame {f.index}: could not be encoded as JPEG")
    det = f.detection
    reason: str | None
    if det is None:
        reason = "no hand detected"
    elif det.handedness != r.config.hand:
        reason = f"a {det.handedness} hand; {r.config.name} follows a {r.config.hand} hand"
    else:
        reason = None if f.result is not None else "the detected hand could not be retargeted"
    size = (f.rgb.shape[1], f.rgb.shape[0])
    t = f.index / fps if fps > 0 else None
    return image_frame(jpeg.tobytes(), size, det, f.result, f.retarget_ms, reason, t=t, seq=f.index)
