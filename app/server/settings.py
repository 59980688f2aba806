"""Service settings, validated once at start-up: defaults, then ``HANDRETARGET_*`` variables, then flags.

Binding beyond the loopback interface needs a bearer token: an open port on a network would otherwise let
anyone drive the robot hand.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, SecretStr, ValidationError, field_validator, model_validator

from handretarget.config import available_configs
from handretarget.errors import RetargetError
from handretarget.network import is_loopback
from handretarget.vision.mediapipe_hands import DEFAULT_MODEL, unknown_model

ENV_PREFIX = "HANDRETARGET_"
MIN_TOKEN_CHARS = 16


class SettingsError(RetargetError, ValueError):
    """Settings that cannot start the service; the message names the variable and the problem."""


class Settings(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    host: str = Field("127.0.0.1", description="Interface to bind; beyond loopback a token is required.")
    port: int = Field(8000, ge=0, le=65535, description="TCP port (0: any free port).")
    token: SecretStr | None = Field(None, description="Bearer token; when set every route but /health needs it.")
    max_body_bytes: int = Field(8 * 2**20, ge=1024, description="Largest HTTP body or WebSocket message.")
    max_image_pixels: int = Field(3840 * 2160, ge=1, description="Largest image, width × height.")
    decode_min_side: int = Field(
        360, ge=1,  # a 1280×720 camera's frames at half scale; what lower values cost: docs/benchmarks.md
        description="A JPEG is decoded at the smallest 1/2, 1/4 or 1/8 scale keeping this many pixels on its "
        "shorter side: lower decodes faster, the landmarks less precise.",
    )  # fmt: skip
    detector_model: str = Field(
        DEFAULT_MODEL, description="MediaPipe's landmark model: full, or lite (faster, a few millimetres less precise)."
    )
    max_batch_frames: int = Field(4096, ge=1, description="Most hands in one POST /v1/retarget.")
    max_sessions: int = Field(64, ge=1, description="Most live sessions; creating one more answers 429.")
    session_idle_s: float = Field(300.0, gt=0, allow_inf_nan=False, description="A session unused this long ends.")
    udp_host: str = Field("127.0.0.1", description="Where /v1/teleop sends the remote hand's joint commands.")
    udp_port: int | None = Field(None, ge=1, le=65535, description="UDP port for them; unset: no UDP output.")
    udp_rate_hz: float = Field(200.0, gt=0, le=10_000, allow_inf_nan=False, description="UDP send rate (Hz).")
    udp_format: Literal["json", "binary"] = Field("json", description="UDP packet layout (app/teleop/udp.py).")
    glove: str = Field("cyberglove_18", description="Glove calibration (models/gloves/<name>.yaml), every glove's.")
    data_dir: Path = Field(
        Path("~/.handretarget"), validate_default=True,  # so that the default's ~ is expanded too
        description="Where the server keeps what it stores (exoskeleton calibrations, recordings).",
    )
    viewer_port: int | None = Field(
        None, ge=0, le=65535, description="Port of the browser viewer (loopback only, no token); unset: no viewer."
    )
    urdf_dir: Path | None = Field(
        None, description="The folder of the URDFs users bring, laid out like dex-urdf's robots/hands: configs "
        "name files there as ${urdf_dir}/NAME/FILE.urdf (the loader reads HANDRETARGET_URDF_DIR itself).",
    )
    preload: tuple[str, ...] = Field(
        ("allegro_right",), description="Robot configs loaded and warmed up at start (comma-separated in env)."
    )

    @field_validator("token", mode="before")
    @classmethod
    def _blank_is_none(cls, value):
        if isinstance(value, str):
            value = value.strip()
            return value or None
        return value

    @field_validator("data_dir")
    @classmethod
    def _expand(cls, value: Path) -> Path:
        return value.expanduser()

    @field_validator("urdf_dir")
    @classmethod
    def _a_folder(cls, value: Path | None) -> Path | None:
        if value is not None and not value.expanduser().is_dir():
            raise ValueError(f"{str(value)!r} is not a folder")
        return None if value is None else value.expanduser()

    @field_validator("preload", mode="before")
    @classmethod
    def _split(cls, value):
        if isinstance(value, str):
            return tuple(name.strip() for name in value.split(",") if name.strip())
        return value

    @field_validator("glove")
    @classmethod
    def _glove_known(cls, value: str) -> str:
        from handretarget.human.glove import (
            GloveCalibration,  # reads the file: a bad name fails at start-up, not per session
        )

        GloveCalibration.load(value)
        return value

    @field_validator("detector_model")
    @classmethod
    def _model_known(cls, value: str) -> str:
        if why := unknown_model(value):
            raise ValueError(why)
        return value

    @field_validator("preload")
    @classmethod
    def _known(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        unknown = sorted(set(value) - set(available_configs()))
        if unknown:
            raise ValueError(f"unknown robot config(s) {unknown}; known: {available_configs()}")
        return value

    @model_validator(mode="after")
    def _check(self) -> Settings:
        if self.token is not None and len(self.token.get_secret_value()) < MIN_TOKEN_CHARS:
            raise ValueError(f"{ENV_PREFIX}TOKEN must be at least {MIN_TOKEN_CHARS} characters")
        if not is_loopback(self.host) and self.token is None:
            raise ValueError(
                f"binding to {self.host!r} (not loopback) needs a bearer token: set {ENV_PREFIX}TOKEN, e.g. "
                "to the output of `python -c 'import secrets; print(secrets.token_urlsafe(32))'`"
            )
        return self

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides) -> Settings:
        """``HANDRETARGET_<FIELD>`` variables, then ``overrides`` (those that are not None)."""
        environ = os.environ if environ is None else environ
        raw: dict = {}
        for name in cls.model_fields:
            if (value := environ.get(ENV_PREFIX + name.upper())) is not None:
                raw[name] = value
        raw.update({k: v for k, v in overrides.items() if v is not None})
        try:
            return cls.model_validate(raw)
        except ValidationError as exc:
            raise SettingsError(f"invalid settings: {_describe(exc)}") from None

    def token_value(self) -> str | None:
        return None if self.token is None else self.token.get_secret_value()


def _describe(exc: ValidationError) -> str:
    parts = []
    for e in exc.errors():
        where = ".".join(map(str, e["loc"]))
        message = e["msg"].removeprefix("Value error, ")
        parts.append(f"{ENV_PREFIX}{where.upper()}: {message}" if where else message)
    return "; ".join(parts)
