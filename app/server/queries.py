"""The WebSocket routes' query strings, as models: a WebSocket route reads its query itself, before the
handshake, so that a refusal is an HTTP answer with the usual error body.

``token`` is not here: ``check_token`` reads it before these are parsed, so a client without it learns
nothing of the rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from handretarget.errors import InvalidInput
from handretarget.server.errors import summarise
from handretarget.server.exo_schemas import CalibrationId, Leader
from handretarget.server.schemas import RobotName, SessionId
from handretarget.teleop.delay import DelayParams

Q = TypeVar("Q", bound="_Query")


class _Query(BaseModel):
    """Lax, since a query string is text ("0.5", "true"); unknown parameters are ignored and an empty value
    is taken as absent, as a browser's form sends them."""

    model_config = ConfigDict(frozen=True, extra="ignore", allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _empty_is_absent(cls, data):
        return {k: v for k, v in data.items() if v != ""} if isinstance(data, dict) else data


class StreamQuery(_Query):
    robot: RobotName | None = Field(None, description="Default: the session's robot, else allegro_right.")
    session: SessionId | None = Field(None, description="Use this HTTP session's streaming state.")
    mirrored: bool = Field(False, description="Without a session: images are a mirrored (selfie) view.")


class ExoQuery(_Query):
    calibration: CalibrationId | None = Field(None, description="An id from POST /v1/calibrations; none: record one.")
    robot: RobotName | None = Field(None, description="Also drive this robot from the reconstructed hand.")
    session: SessionId | None = Field(
        None, description="Drive the robot on this HTTP session (its warm start, filter and recording)."
    )
    ring: Leader = Field("middle", description="What the ring finger follows (a tracked finger, or rest).")
    little: Leader = Field("middle", description="What the little finger follows.")


class TeleopQuery(_Query):
    robot: RobotName | None = Field(
        None, description="A config with a grasp: section. Default: the session's robot, else three_finger."
    )
    session: SessionId | None = Field(
        None, description="Record on this HTTP session (its recording, while one runs); its robot is driven."
    )
    display: bool = Field(True, description="Run the local predictive simulation.")
    delay_s: float = Field(DelayParams.model_fields["constant_s"].default, description="T_m, the constant delay.")
    seed: int = Field(DelayParams.model_fields["seed"].default, description="The jitter's seed.")


def parse_query(model: type[Q], params: Mapping[str, str]) -> Q:
    """The query as ``model``, or InvalidInput naming the bad parameter."""
    try:
        return model.model_validate(dict(params.items()))
    except ValidationError as exc:
        raise InvalidInput(f"query: {summarise(exc.errors())}") from None
