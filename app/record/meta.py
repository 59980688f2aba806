"""What a recording says about itself and its episodes: the header written once, and the rows read back.

The config hash is the sha256 of the resolved robot config as canonical JSON (sorted keys, no spaces), so
two recordings made with the same effective config, however its YAML was spelled, carry the same hash.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Literal

from pydantic import BaseModel

ClosedBy = Literal["stop", "recovered"]


def config_json(config: BaseModel | dict) -> str:
    """The resolved config as canonical JSON text."""
    data = config.model_dump(mode="json") if isinstance(config, BaseModel) else config
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


def config_hash(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True, kw_only=True)
class RecordingMeta:
    """What the writer is told when a recording starts."""

    robot: str  # the config's name
    joint_names: list[str]  # the order of every frame's qpos
    config: str  # config_json(...) of the resolved config
    operator: str = ""
    calibration: str | None = None  # the exoskeleton calibration id, when one drives the stream
    source: str = ""  # where the frames come from: "session <id>", "video <path>"

    @classmethod
    def of(cls, config, *, robot: str | None = None, **fields) -> RecordingMeta:
        """The recording of a robot ``config`` (its name, joint order and resolved fields; ``robot``: the
        name the server knows it by, where that is the file's and not the config's); ``fields`` the rest."""
        return cls(robot=robot or config.name, joint_names=list(config.joint_names), config=config_json(config),
                   **fields)  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class EpisodeInfo:
    index: int  # 0, 1, ... within the recording
    task: str
    started: float  # s since the epoch, server clock
    closed: float | None  # when stopped, or the last frame's time when recovered; None while open
    closed_by: ClosedBy | None
    frames: int

    def to_json(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, kw_only=True)
class RecordingInfo:
    id: str
    created: float  # s since the epoch
    robot: str
    joint_names: list[str]
    config_hash: str  # sha256 hex of ``config``
    config: str  # the resolved robot config, canonical JSON
    operator: str
    calibration: str | None
    source: str
    stopped: float | None  # None while a writer holds it (or a crashed one left it, until recovered)
    stopped_by: ClosedBy | None
    episodes: list[EpisodeInfo] = field(default_factory=list)

    @property
    def frames(self) -> int:
        return sum(e.frames for e in self.episodes)

    def to_json(self) -> dict:
        """Everything but the config text itself (its hash stands for it)."""
        body = asdict(self)
        del body["config"]
        body["frames"] = self.frames
        return body
