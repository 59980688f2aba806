"""Request and response bodies of ``/v1/recordings``, split by direction as in ``handretarget.server.schemas``."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field, Strict

from handretarget.record import ID_PATTERN, RecordingInfo
from handretarget.server.exo_schemas import CalibrationId, Operator
from handretarget.server.schemas import SessionId, _Request

RecordingId = Annotated[str, Field(pattern=ID_PATTERN, description="An id from POST /v1/recordings.")]
Task = Annotated[str, Strict(), Field(min_length=1, max_length=1000, description="What the episode shows, in words "
                                      "a policy is trained on, e.g. 'pick up the red cube'.")]  # fmt: skip
ClosedBy = Literal["stop", "recovered"]

# ---- requests -------------------------------------------------------------------------------------------


class RecordingCreate(_Request):
    session: SessionId = Field(description="The HTTP session (POST /v1/sessions) whose solved frames are recorded.")
    operator: Operator = Field("", description="Who operates.")
    calibration: CalibrationId | None = Field(None, description="The exoskeleton calibration in use, if any.")
    task: Task | None = Field(None, description="Open the first episode at once, with this task.")


class EpisodeCreate(_Request):
    task: Task


# ---- responses ------------------------------------------------------------------------------------------


class EpisodeResponse(BaseModel):
    index: int
    task: str
    started: float = Field(description="s since the epoch, server clock")
    closed: float | None = Field(description="When stopped, or its last frame's time when recovered; null: open.")
    closed_by: ClosedBy | None
    frames: int


class RecordingResponse(BaseModel):
    id: str
    state: Literal["recording", "stopped"]
    session: str | None = Field(description="The session it records, while it does.")
    episode: int | None = Field(description="The open episode's index; frames are written only while one is open.")
    robot: str
    joint_names: list[str] = Field(description="The order of every frame's qpos.")
    config_hash: str = Field(description="sha256 of the resolved robot config (canonical JSON).")
    operator: str
    calibration: str | None
    created: float
    stopped: float | None
    stopped_by: ClosedBy | None
    stopped_reason: str | None = Field(description="Why this server stopped it, e.g. a full disk; null if unknown.")
    frames: int
    episodes: list[EpisodeResponse]

    @classmethod
    def of(cls, info: RecordingInfo, *, state: Literal["recording", "stopped"], session: str | None = None,
           episode: int | None = None, stopped_reason: str | None = None) -> RecordingResponse:  # fmt: skip
        """The body of ``GET /v1/recordings/{id}``: the stored ``info`` and what its writer knows beyond the file."""
        return cls(
            id=info.id, state=state, session=session, episode=episode, robot=info.robot, joint_names=info.joint_names,
            config_hash=info.config_hash, operator=info.operator, calibration=info.calibration, created=info.created,
            stopped=info.stopped, stopped_by=info.stopped_by, stopped_reason=stopped_reason, frames=info.frames,
            episodes=[EpisodeResponse(**e.to_json()) for e in info.episodes],
        )  # fmt: skip

    @classmethod
    def from_file(cls, info: RecordingInfo) -> RecordingResponse:
        """As the file alone tells it (the command line; no server): recording while a writer holds it
        (``stopped`` unset), with the episode it holds open. The session it records and why a server stopped it
        are not in the file: null."""
        if info.stopped is not None:
            return cls.of(info, state="stopped")
        open_episodes = [e.index for e in info.episodes if e.closed is None]
        return cls.of(info, state="recording", episode=open_episodes[-1] if open_episodes else None)


class RecordingList(BaseModel):
    recordings: list[RecordingResponse] = Field(description="Oldest first.")


class RecordingDeleted(BaseModel):
    id: str
    deleted: Literal[True] = True
