"""The WebSocket messages of ``/v1/stream`` and ``/v1/teleop``; ``handretarget.server.transport`` carries them.

Wire format (JSON text messages, every one an object with a ``type``):

- client → server: ``keypoints``; ``hand``: one reading of any input device (``handretarget.human.devices``);
  ``frame``: an optional header giving ``seq``/``t``/``robot`` to the
  binary message that follows it. A binary message is one encoded image; without a header its ``seq`` is
  one more than the previous message's (1 for the first), so a camera that sends only images reads 1, 2, ...
  ``teleop`` (``/v1/teleop`` only): keypoints or glove values, a base offset.
- server → client: ``result``, ``teleop_state`` and ``error``.

Incoming fields are the HTTP requests' types (``handretarget.server.schemas``), so a bound or a choice is stated once
for both. They are strict as the requests are, and each optional field may also be null; the routes give
the defaults.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

from pydantic import ConfigDict, StrictFloat
from starlette.websockets import WebSocket

from handretarget.server.errors import describe
from handretarget.server.exo_schemas import FramePoses, Operator
from handretarget.server.schemas import (
    DeviceKind,
    Frame,
    Hand,
    Hands,
    ImageSize,
    Landmarks,
    Point,
    RobotName,
    Seq,
    Timestamp,
)
from handretarget.server.transport import Binary, Header, Incoming, Message, pump
from handretarget.server.wire import CommandOut, FrameOut

P = TypeVar("P")
_STRICT = ConfigDict(extra="forbid")  # and the fields are strict types: no "1" for 1, no true for 1.0

# ---- client → server --------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class KeypointsMessage(Incoming):
    """One hand; T hands (T, 21, 3) are well formed, and ``/v1/stream`` refuses them as one message."""

    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "keypoints"
    keypoints: Hand | Hands
    seq: Seq | None = None
    t: Timestamp | None = None
    robot: RobotName | None = None
    frame: Frame | None = None
    landmarks: Landmarks | None = None
    image_size: ImageSize | None = None


@dataclass(frozen=True, kw_only=True)
class HandMessage(Incoming):
    """One reading of an input device (``GET /v1/devices`` lists the kinds and their fields)."""

    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "hand"
    device: DeviceKind
    reading: dict[str, Any]
    seq: Seq | None = None
    t: Timestamp | None = None
    robot: RobotName | None = None


@dataclass(frozen=True, kw_only=True)
class FrameHeader(Header):
    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "frame"
    seq: Seq | None = None
    t: Timestamp | None = None
    robot: RobotName | None = None


@dataclass(frozen=True, kw_only=True)
class ImageMessage(Binary):
    """The encoded image, and what its header, if any, said."""

    type: ClassVar[str] = "image"
    t: float | None = None
    robot: str | None = None


@dataclass(frozen=True, kw_only=True)
class TeleopCommandMessage(Incoming):
    """``/v1/teleop``: one hand, as keypoints or as raw glove values, and where to move the hand's base."""

    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "teleop"
    keypoints: Hand | None = None
    glove: list[StrictFloat] | None = None
    device: DeviceKind | None = None  # with reading: any input device's reading instead of keypoints or glove
    reading: dict[str, Any] | None = None
    frame: Frame | None = None
    base: Point | None = None  # metres; the session bounds it
    seq: Seq | None = None
    t: Timestamp | None = None


@dataclass(frozen=True, kw_only=True)
class ExoMessage(Incoming):
    """``/v1/exoskeleton``: one exoskeleton frame, the thumb, index and middle fingertip poses."""

    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "exo"
    poses: FramePoses
    seq: Seq | None = None
    t: Timestamp | None = None


@dataclass(frozen=True, kw_only=True)
class ExoCalibrateMessage(Incoming):
    """``/v1/exoskeleton``: calibrate from the frames recorded on this connection, and switch to it."""

    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "exo_calibrate"
    operator: Operator = ""
    seq: Seq | None = None


INCOMING: dict[str, type[Incoming]] = {
    m.type: m
    for m in (KeypointsMessage, HandMessage, FrameHeader, TeleopCommandMessage, ExoMessage, ExoCalibrateMessage)
}


# ---- server → client --------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class ResultMessage(CommandOut, Message):
    """The HTTP answer's fields (``wire.CommandOut``), and the stream's stamps."""

    type: ClassVar[str] = "result"
    t: float | None = None
    server_ms: float | None = None  # receipt of the message → reply ready
    dropped: int = 0  # messages on this connection overwritten before they were solved, so far


@dataclass(frozen=True, kw_only=True)
class FrameResultMessage(ResultMessage, FrameOut):
    """An image's answer (``wire.FrameOut``): ``hand`` is null, not left out, when there is none."""

    _keep_null: ClassVar[frozenset[str]] = frozenset({"hand"})


@dataclass(frozen=True, kw_only=True)
class TeleopStateMessage(Message):
    """``/v1/teleop``'s answer: the command, the predictive display's state, the remote hand's state as
    executed by now, and the remote state that has come back to the operator (each null when none yet)."""

    type: ClassVar[str] = "teleop_state"
    _keep_null: ClassVar[frozenset[str]] = frozenset({"master", "slave", "feedback"})
    seq: int | None = None
    t: float | None = None
    robot: str | None = None
    joint_names: list[str] | None = None
    qpos: list[float] | None = None
    master: dict | None = None
    slave: dict | None = None
    feedback: dict | None = None
    in_flight: int = 0
    clock_s: float | None = None  # the session's clock at this command (the client's t, or server seconds)
    server_ms: float | None = None
    dropped: int = 0


@dataclass(frozen=True, kw_only=True)
class HumanJointsMessage(Message):
    """``/v1/exoskeleton``'s answer: the operator's joint angles, and the robot's joints when one is driven."""

    type: ClassVar[str] = "human_joints"
    seq: int | None = None
    t: float | None = None
    calibration: str | None = None
    joint_names: list[str] | None = None
    joint_angles: list[float] | None = None
    reachable: list[bool] | None = None  # thumb, index, middle
    consistent: list[bool] | None = None  # thumb, index, middle: the fused IK's two PIP estimates agreed
    robot: str | None = None
    qpos: list[float] | None = None
    server_ms: float | None = None
    dropped: int = 0


@dataclass(frozen=True, kw_only=True)
class RecordedMessage(Message):
    """``/v1/exoskeleton`` before a calibration: how many frames are recorded for it."""

    type: ClassVar[str] = "recorded"
    seq: int | None = None
    t: float | None = None
    frames: int = 0
    server_ms: float | None = None
    dropped: int = 0


@dataclass(frozen=True, kw_only=True)
class CalibrationMessage(Message):
    """``/v1/exoskeleton``'s answer to ``exo_calibrate``: the stored calibration, as ``GET /v1/calibrations/{id}``."""

    type: ClassVar[str] = "calibration"
    seq: int | None = None
    id: str = ""
    operator: str = ""
    fingers: dict = field(default_factory=dict)
    server_ms: float | None = None
    dropped: int = 0


@dataclass(frozen=True, kw_only=True)
class ErrorMessage(Message):
    type: ClassVar[str] = "error"
    error: dict = field(default_factory=dict)  # {"code", "message"}, as the HTTP error body
    seq: int | None = None


def error_reply(exc: BaseException) -> ErrorMessage:
    """Any exception as an error message, through the one mapping the HTTP routes use too."""
    return ErrorMessage(error=describe(exc).body()["error"])


async def serve(
    websocket: WebSocket, *, prepare: Callable[[Message], P], solve: Callable[[Message, P], Message], max_bytes: int
) -> None:
    """``transport.pump`` with this module's messages and error replies: what every WebSocket route runs."""
    await pump(
        websocket, incoming=INCOMING, binary=ImageMessage, prepare=prepare, solve=solve, on_error=error_reply,
        max_bytes=max_bytes,
    )  # fmt: skip
