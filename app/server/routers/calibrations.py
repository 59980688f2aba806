"""``/v1/calibrations``: exoskeleton calibrations, one per operator sweep, stored and chosen by id."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query

from handretarget.human.exoskeleton.calibration import calibrate
from handretarget.server.deps import CalibrationsDep
from handretarget.server.exo_schemas import (
    CalibrationCreate,
    CalibrationDeleted,
    CalibrationId,
    CalibrationList,
    CalibrationResponse,
    Operator,
)
from handretarget.server.schemas import error_responses

router = APIRouter(prefix="/v1", tags=["exoskeleton"])


def _response(calibration_id: str, cal) -> CalibrationResponse:
    body = cal.to_json()
    return CalibrationResponse(id=calibration_id, operator=body["operator"], fingers=body["fingers"])


@router.post("/calibrations", status_code=201, response_model=CalibrationResponse,
             responses=error_responses(401, 422, 507))  # fmt: skip
def create_calibration(body: CalibrationCreate, store: CalibrationsDep) -> CalibrationResponse:
    """Arc-fit each finger's sweep (see docs/exoskeleton.md) and store the calibration."""
    cal = calibrate(body.arcs.model_dump(), operator=body.operator)
    return _response(store.save(cal), cal)


@router.get("/calibrations", response_model=CalibrationList, responses=error_responses(401, 422))
def list_calibrations(
    store: CalibrationsDep, operator: Annotated[Operator | None, Query(description="Only this operator's.")] = None
) -> CalibrationList:
    return CalibrationList(calibrations=store.ids(operator))


@router.get("/calibrations/{calibration_id}", response_model=CalibrationResponse,
            responses=error_responses(401, 404, 422))  # fmt: skip
def get_calibration(calibration_id: Annotated[CalibrationId, Path()], store: CalibrationsDep) -> CalibrationResponse:
    return _response(calibration_id, store.get(calibration_id))


@router.delete("/calibrations/{calibration_id}", response_model=CalibrationDeleted,
               responses=error_responses(401, 404, 422))  # fmt: skip
def delete_calibration(calibration_id: Annotated[CalibrationId, Path()], store: CalibrationsDep) -> CalibrationDeleted:
    store.delete(calibration_id)
    return CalibrationDeleted(id=calibration_id)
