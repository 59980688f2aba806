"""Request and response bodies of the exoskeleton routes (``/v1/calibrations``, ``/v1/exoskeleton``), split by
direction as in ``handretarget.server.schemas``, whose field types they reuse."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict

from handretarget.server.schemas import Point, RobotName, Seq, Timestamp

MAX_SWEEP_POINTS = 20_000
MAX_EXO_FRAMES = 4_096
Metres = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-10.0, le=10.0)]
Unit = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1.5, le=1.5)]
Sweep = Annotated[list[Point], Field(min_length=1, max_length=MAX_SWEEP_POINTS)]
Matrix = Annotated[list[Annotated[list[Metres], Field(min_length=4, max_length=4)]], Field(min_length=4, max_length=4)]
PoseQuat = Annotated[list[Metres], Field(min_length=7, max_length=7, description="x, y, z (m), qw, qx, qy, qz")]
FramePoses = Annotated[list[Matrix], Field(min_length=3, max_length=3)] | Annotated[
    list[PoseQuat], Field(min_length=3, max_length=3)
]
CalibrationId = Annotated[str, Field(min_length=1, max_length=80, pattern=r"^[A-Za-z0-9_.-]+$")]
Operator = Annotated[str, Field(max_length=40, pattern=r"^[A-Za-z0-9_.-]*$")]


class _Request(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False)


class Arcs(_Request):
    thumb: Sweep
    index: Sweep
    middle: Sweep


class CalibrationCreate(_Request):
    operator: Operator = ""
    arcs: Arcs = Field(description="One sweep per tracked finger: fingertip positions (m, {W}), in time order.")


Leader = Literal["thumb", "index", "middle", "rest"]


class Follow(_Request):
    """What the untracked fingers follow: a tracked finger's angles, or "rest" (zeros)."""

    ring: Leader = "middle"
    little: Leader = "middle"


class ExoFrames(_Request):
    calibration: CalibrationId = Field(description="An id from POST /v1/calibrations.")
    poses: FramePoses | Annotated[list[FramePoses], Field(min_length=1, max_length=MAX_EXO_FRAMES)] = Field(
        description="One frame: thumb, index, middle fingertip poses (4×4, or x y z qw qx qy qz); or T frames."
    )
    robot: RobotName | None = Field(None, description="Also retarget the reconstructed hand onto this robot.")
    follow: Follow = Follow()
    seq: Seq | None = None
    t: Timestamp | None = None


class FingerFit(BaseModel):
    plane_normal: list[float]
    plane_offset_m: float
    plane_method: Literal["z-form", "svd"]
    plane_condition: float | None = Field(description="of the z-form's design matrix; null: unbounded")
    residual_rms_m: float
    out_of_plane_rms_m: float
    span_deg: float
    kkt_condition: float | None
    base_std_m: float | None = Field(description="σ of the fitted base (m), how well the sweep fixed it; null: not")
    sweep_sign: float


class FingerOut(BaseModel):
    base_position_m: list[float]
    length_m: float
    phalanges_m: list[float]
    coupling: float
    T_W_B: list[list[float]]
    fit: FingerFit | None
    warnings: list[str]


class CalibrationResponse(BaseModel):
    id: str
    operator: str
    fingers: dict[str, FingerOut]


class CalibrationList(BaseModel):
    calibrations: list[str]


class CalibrationDeleted(BaseModel):
    id: str
    deleted: Literal[True] = True


class ExoJoints(BaseModel):
    """Shaped like the request: (20,) and (3,) for one frame, (T, 20) and (T, 3) for T."""

    calibration: str
    joint_names: list[str] = Field(description="The human hand's 20 joints (app/human/hand_model.py).")
    joint_angles: list[float] | list[list[float]] = Field(description="rad")
    reachable: list[bool] | list[list[bool]] = Field(description="thumb, index, middle: the IK reached the pose")
    consistent: list[bool] | list[list[bool]] = Field(
        description="thumb, index, middle: the fused IK's two PIP estimates agreed (false: a DIP off κ·PIP)"
    )
    robot: str | None = None
    robot_joint_names: list[str] | None = None
    qpos: list[float] | list[list[float]] | None = Field(None, description="The robot's joints, when asked.")
    seq: int | None = None
