"""``/v1/recordings``: record an HTTP session's frames into episodes, crash-safe (``handretarget.record``).

Start a recording on a session (``POST /v1/sessions``), open an episode per task, and stream on that
session (``/v1/stream?session=``, ``/v1/frames?session=``, ``/v1/retarget`` with ``session``): each frame
solved while an episode is open is on disk before its answer is sent.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from handretarget.errors import UnknownRecording
from handretarget.server.deps import CalibrationsDep, RecordingsDep
from handretarget.server.record_schemas import (
    EpisodeCreate,
    EpisodeResponse,
    RecordingCreate,
    RecordingDeleted,
    RecordingId,
    RecordingList,
    RecordingResponse,
)
from handretarget.server.recordings import Recordings, RecordingView
from handretarget.server.schemas import error_responses

router = APIRouter(prefix="/v1", tags=["recordings"])
IdPath = Annotated[RecordingId, Path()]
IndexPath = Annotated[int, Path(ge=0, le=2**31, description="The episode's index in its recording.")]


def _response(view: RecordingView) -> RecordingResponse:
    recorder = view.recorder
    stopped_reason = None if recorder is None else recorder.stopped_reason
    if recorder is None or not view.live:
        return RecordingResponse.of(view.info, state="stopped", stopped_reason=stopped_reason)
    return RecordingResponse.of(view.info, state="recording", session=recorder.session_id,
                                episode=recorder.writer.episode, stopped_reason=stopped_reason)  # fmt: skip


def _episode(recordings: Recordings, recording_id: str, index: int) -> EpisodeResponse:
    for e in recordings.view(recording_id).info.episodes:
        if e.index == index:
            return EpisodeResponse(**e.to_json())
    raise UnknownRecording(f"recording {recording_id}: no episode {index}")


@router.post("/recordings", status_code=201, response_model=RecordingResponse,
             responses=error_responses(401, 404, 409, 422, 507))  # fmt: skip
def start_recording(
    body: RecordingCreate, recordings: RecordingsDep, calibrations: CalibrationsDep
) -> RecordingResponse:
    """Record the session's solved frames from now on (404: no such session or calibration; 409: it already
    records; 507: the data directory cannot be written)."""
    if body.calibration is not None:
        calibrations.get(body.calibration)
    return _response(recordings.start(body.session, operator=body.operator, calibration=body.calibration,
                                      task=body.task))  # fmt: skip


@router.get("/recordings", response_model=RecordingList, responses=error_responses(401))
def list_recordings(recordings: RecordingsDep) -> RecordingList:
    return RecordingList(recordings=[_response(v) for v in recordings.list()])


@router.get("/recordings/{recording_id}", response_model=RecordingResponse, responses=error_responses(401, 404, 422))
def get_recording(recording_id: IdPath, recordings: RecordingsDep) -> RecordingResponse:
    return _response(recordings.view(recording_id))


@router.post("/recordings/{recording_id}/episodes", status_code=201, response_model=EpisodeResponse,
             responses=error_responses(401, 404, 409, 422, 507))  # fmt: skip
def start_episode(recording_id: IdPath, body: EpisodeCreate, recordings: RecordingsDep) -> EpisodeResponse:
    """A new episode; the open one, if any, is closed as stopped (409: the recording has stopped)."""
    index = recordings.begin_episode(recording_id, body.task)
    return _episode(recordings, recording_id, index)


@router.post("/recordings/{recording_id}/episodes/{index}/stop", response_model=EpisodeResponse,
             responses=error_responses(401, 404, 422, 507))  # fmt: skip
def stop_episode(recording_id: IdPath, index: IndexPath, recordings: RecordingsDep) -> EpisodeResponse:
    """Close the episode (frames are not recorded until the next one); an episode already closed is returned
    as it is."""
    recordings.end_episode(recording_id, index)
    return _episode(recordings, recording_id, index)


@router.post("/recordings/{recording_id}/stop", response_model=RecordingResponse,
             responses=error_responses(401, 404, 422))  # fmt: skip
def stop_recording(recording_id: IdPath, recordings: RecordingsDep) -> RecordingResponse:
    """Stop recording; the session streams on unrecorded. Stopping a stopped recording changes nothing."""
    recordings.stop(recording_id)
    return _response(recordings.view(recording_id))


@router.delete("/recordings/{recording_id}", response_model=RecordingDeleted,
               responses=error_responses(401, 404, 422, 507))  # fmt: skip
def delete_recording(recording_id: IdPath, recordings: RecordingsDep) -> RecordingDeleted:
    """Remove it from disk, stopping it first if it records."""
    recordings.delete(recording_id)
    return RecordingDeleted(id=recording_id)
