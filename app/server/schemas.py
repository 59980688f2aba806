"""Request and response bodies, split by direction; their field names are the WebSocket messages' too.

Requests are strict (no strings for numbers, no extra keys) and finite: Python's JSON parser accepts ``NaN``
and ``1e999`` (inf), which JSON itself has no room for, so every float is checked here. Shapes are checked
by the schema; meaning (a degenerate palm, an unknown robot) by the retargeter behind it. The field types
below are strict themselves, so the WebSocket messages that reuse them (``handretarget.server.messages``) are too.
"""

from __future__ import annotations

from http import HTTPStatus
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict
from pydantic.config import JsonValue

from handretarget.retarget.filters import FilterParams

DEFAULT_ROBOT = "allegro_right"
N_KEYPOINTS = 21

MAX_COORDINATE = 1e3  # |x| (metres, or normalised image units): beyond it no hand, only overflow in the solver
Coordinate = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Point = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Hand = Annotated[list[Point], Field(min_length=N_KEYPOINTS, max_length=N_KEYPOINTS)]
Hands = Annotated[list[Hand], Field(min_length=1)]
RobotName = Annotated[
    str, Strict(), Field(min_length=1, max_length=128, description="A config name from GET /v1/robots.")
]
SessionId = Annotated[str, Strict(), Field(min_length=1, max_length=64, description="An id from POST /v1/sessions.")]
DeviceKind = Annotated[str, Field(min_length=1, max_length=64, description="An input device: GET /v1/devices.")]
Seq = Annotated[int, Strict(), Field(ge=-(2**63), le=2**63 - 1, description="The client's sequence number, echoed.")]
Timestamp = Annotated[
    float, Strict(), Field(allow_inf_nan=False, description="Client timestamp (s), echoed; drives one_euro.")
]
Frame = Literal["world", "wrist"]
Landmarks = Literal["world", "image"]
ImageSize = Annotated[list[Annotated[int, Strict(), Field(ge=1, le=65535)]], Field(min_length=2, max_length=2)]

# A right hand, open, in the human wrist frame (metres): fixtures/synthetic_sequences.npz, open_close[0].
# JSON values, as the schemas' examples take them.
EXAMPLE_HAND: list[JsonValue] = [
    [0.0, 0.0, 0.0],
    [0.009, 0.029, 0.025],
    [0.02, 0.064, 0.051],
    [0.025, 0.086, 0.07],
    [0.031, 0.107, 0.084],
    [0.0, 0.025, 0.09],
    [0.0, 0.031, 0.128],
    [0.001, 0.033, 0.149],
    [0.0, 0.036, 0.168],
    [0.0, 0.0, 0.091],
    [-0.001, 0.0, 0.134],
    [0.0, 0.0, 0.16],
    [0.0, 0.0, 0.18],
    [0.001, -0.02, 0.087],
    [0.001, -0.025, 0.126],
    [0.0, -0.028, 0.151],
    [0.001, -0.031, 0.171],
    [-0.001, -0.034, 0.072],
    [-0.001, -0.045, 0.102],
    [0.0, -0.052, 0.118],
    [0.0, -0.058, 0.137],
]
EXAMPLE_JOINTS: list[JsonValue] = [f"joint_{i}.0" for i in range(16)]
EXAMPLE_QPOS: list[JsonValue] = [0.0, 0.05, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.36, 0.2, 0.0, 0.1]


class _Request(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False)


# ---- requests -------------------------------------------------------------------------------------------


class HandRequest(_Request):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"device": "glove", "reading": {"values": [128.0] * 18}, "robot": "allegro_right"}]
        }
    )

    robot: RobotName | None = Field(None, description=f"Default: the session's robot, else {DEFAULT_ROBOT}.")
    device: DeviceKind
    reading: dict[str, Any] = Field(description="The reading's fields, as GET /v1/devices gives them for the device.")
    session: SessionId | None = Field(None, description="Solve on this HTTP session's stream (warm start, filter).")
    seq: Seq | None = None
    t: Timestamp | None = None


class DevicesResponse(BaseModel):
    devices: dict[str, dict[str, Any]] = Field(
        description="Each input device's kind and the JSON schema of one reading."
    )


class RetargetRequest(_Request):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {"robot": "allegro_right", "keypoints": EXAMPLE_HAND, "frame": "wrist", "seq": 1},
                {"keypoints": [EXAMPLE_HAND, EXAMPLE_HAND], "frame": "wrist"},
            ]
        }
    )

    robot: RobotName | None = Field(None, description=f"Default: the session's robot, else {DEFAULT_ROBOT}.")
    keypoints: Hand | Hands = Field(
        description="One hand (21, 3) or T hands (T, 21, 3), MediaPipe order; metres unless landmarks=image."
    )
    frame: Frame = Field(
        "world", description="world: any frame (the wrist frame is estimated); wrist: already the human wrist frame."
    )
    landmarks: Landmarks = Field(
        "world", description="image: MediaPipe's normalised x, y (and relative z); needs image_size."
    )
    image_size: ImageSize | None = Field(None, description="[width, height] pixels, for landmarks=image.")
    session: SessionId | None = Field(
        None, description="Solve on this session's streaming state (warm start, filter), frames in order."
    )
    seq: Seq | None = None
    t: Timestamp | None = None


class FilterSpec(FilterParams):
    """The output filter of a session (``app/retarget/filters.py``); finite parameters only."""

    model_config = ConfigDict(allow_inf_nan=False, strict=True)


class SessionCreate(_Request):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"robot": "allegro_right", "filter": {"kind": "one_euro", "min_cutoff": 1.0, "beta": 0.3}}]
        }
    )

    robot: RobotName = DEFAULT_ROBOT
    filter: FilterSpec | None = Field(None, description="Output filter; default: the robot config's.")
    warm_start: bool = Field(True, description="Start each solve from the previous answer (false: cold).")
    mirrored: bool = Field(False, description="POST /v1/frames images are a mirrored (selfie) view.")


# ---- responses ------------------------------------------------------------------------------------------


class ErrorDetail(BaseModel):
    code: str = Field(description="Machine-readable, e.g. invalid_input, unknown_robot, payload_too_large.")
    message: str = Field(description="What was wrong, naming the field.")


class ErrorResponse(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"error": {"code": "unknown_robot", "message": "unknown robot config 'x': one of [...]"}}]
        }
    )

    error: ErrorDetail


class HealthResponse(BaseModel):
    model_config = ConfigDict(json_schema_extra={"examples": [{"status": "ok", "version": "0.1.0"}]})

    status: Literal["ok"] = "ok"
    version: str


class JointInfo(BaseModel):
    name: str
    lower: float = Field(description="rad")
    upper: float = Field(description="rad")


class RobotInfo(BaseModel):
    name: str
    hand: Literal["right", "left"] = Field(description="The human hand it follows.")
    joint_names: list[str] = Field(description="The order of qpos.")
    joints: list[JointInfo]


class RobotsResponse(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "default": DEFAULT_ROBOT,
                    "robots": [
                        {
                            "name": "allegro_right",
                            "hand": "right",
                            "joint_names": EXAMPLE_JOINTS[:1],
                            "joints": [{"name": "joint_0.0", "lower": -0.47, "upper": 0.47}],
                        }
                    ],
                    "unavailable": {"inspire_right": "… urdf: this config reads 'inspire_hand/inspire_hand_right."
                                    "urdf' from the URDF folder, which is not set: set HANDRETARGET_URDF_DIR …"},
                }
            ]
        }
    )

    default: str
    robots: list[RobotInfo] = Field(description="The robots the service can drive.")
    unavailable: dict[str, str] = Field(
        default_factory=dict, description="Configs that cannot be built here (a URDF the user brings that the server "
        "lacks, or another version of it), each with why."
    )


class SessionResponse(BaseModel):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "session": "Zb3k0y1pQ2mW7f0d8QyVtA",
                    "robot": "allegro_right",
                    "filter": {
                        "kind": "none",
                        "alpha": 0.5,
                        "rate_hz": 30.0,
                        "min_cutoff": 1.0,
                        "beta": 0.3,
                        "d_cutoff": 1.0,
                    },
                    "warm_start": True,
                    "mirrored": False,
                    "idle_timeout_s": 300.0,
                }
            ]
        }
    )

    session: str
    robot: str
    filter: FilterParams
    warm_start: bool
    mirrored: bool
    idle_timeout_s: float = Field(description="The session ends after this long without a request.")


class SessionDeleted(BaseModel):
    session: str
    deleted: Literal[True] = True


def error_responses(*statuses: int) -> dict:
    """``responses=`` for a route: these statuses carry ``ErrorResponse`` (the OpenAPI schema shows it)."""
    return {s: {"model": ErrorResponse, "description": HTTPStatus(s).phrase} for s in statuses}


# -- /v1/check ---------------------------------------------------------------------------------------------
Angle = Annotated[float, Field(allow_inf_nan=False, ge=-100.0, le=100.0)]
MAX_CHECK_FRAMES = 1_000  # seconds of PyBullet per request (docs/benchmarks.md); longer: the check command


class CheckRequest(_Request):
    model_config = ConfigDict(json_schema_extra={"examples": [{"robot": "allegro_right", "qpos": [[0.0] * 16]}]})

    robot: RobotName | None = Field(None, description=f"Default: {DEFAULT_ROBOT}.")
    qpos: Annotated[list[Annotated[list[Angle], Field(min_length=1, max_length=32)]], Field(
        min_length=1, max_length=MAX_CHECK_FRAMES
    )] = Field(description="(T, N) joint angles in the robot's joint_names order (GET /v1/robots).")  # fmt: skip
    objects: list[CheckObject] = Field(
        default_factory=list, max_length=8, description="Objects fixed around the hand: their contacts are reported."
    )


class CheckObject(_Request):
    name: str = Field(description="A grasp-suite object: apple, peach, building_block, computer_mouse, plush_toy, "
                      "banana, water_bottle, tissue.", examples=["building_block"])  # fmt: skip
    position: Annotated[list[Annotated[float, Field(ge=-1.0, le=1.0, allow_inf_nan=False)]], Field(
        min_length=3, max_length=3
    )] = Field(description="Footprint centre (m) in the hand's base frame; the object is fixed there.")  # fmt: skip


class CollisionOut(BaseModel):
    frame: int
    link_a: str
    link_b: str
    depth_mm: float = Field(description="Penetration depth of the pair at the commanded pose.")


class ContactOut(BaseModel):
    frame: int
    object: str
    link: str
    normal_force_n: float = Field(description="Normal force (N) the physics applied at this contact point.")
    depth_mm: float


class CheckResponse(BaseModel):
    robot: str
    frames: int
    self_collision_frames: int
    limit_violation_frames: int
    min_limit_margin_rad: float
    tracking_error_rad: dict[str, float] = Field(description="median and max |reached − commanded| (rad).")
    collisions: list[CollisionOut]
    contacts: list[ContactOut] = Field(default_factory=list, description="Hand–object contacts, per frame.")
