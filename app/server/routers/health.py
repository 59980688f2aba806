"""``GET /health``: the process answers. Needs no token, so a load balancer or a script can probe it."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter

from handretarget.server.schemas import HealthResponse

router = APIRouter(tags=["health"])

try:
    VERSION = version("handretarget")
except PackageNotFoundError:  # run from a checkout that was never installed
    VERSION = "0+unknown"


@router.get("/health", response_model=HealthResponse)
def health() -> HealthResponse:
    return HealthResponse(version=VERSION)
