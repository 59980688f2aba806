"""``create_app(settings)``: the FastAPI application. Heavy objects are built in the lifespan, not at import.

Tests pass their own ``robots`` (a registry with a slow or fake loader) and ``detector_factory`` (a fake
detector); ``make serve`` passes neither and gets the configs in ``models/`` and MediaPipe.
"""

from __future__ import annotations

import contextlib
import enum
import functools
import logging
import os

import anyio
from fastapi import FastAPI

from handretarget.config import URDF_DIR_VAR
from handretarget.human.devices import DeviceOptions
from handretarget.human.exoskeleton.store import CalibrationStore
from handretarget.record import RecordingStore
from handretarget.server import errors, logs
from handretarget.server.deps import Authorized
from handretarget.server.detectors import DetectorFactory, Detectors
from handretarget.server.limits import BodyLimit
from handretarget.server.recordings import Recordings
from handretarget.server.registry import RobotRegistry
from handretarget.server.routers import (
    calibrations,
    check,
    devices,
    exo_stream,
    exoskeleton,
    frames,
    health,
    recordings,
    retarget,
    robots,
    sessions,
    stream,
    teleop,
)
from handretarget.server.sessions import SessionStore
from handretarget.server.settings import Settings

log = logging.getLogger(__name__)

ROUTERS = (
    health.router, robots.router, retarget.router, devices.router, frames.router, sessions.router, check.router,
    calibrations.router, exoskeleton.router, recordings.router, stream.router, teleop.router, exo_stream.router,
)  # fmt: skip
class _Default(enum.Enum):
    DEFAULT = "default"


DEFAULT = _Default.DEFAULT  # "build the default": MediaPipe when handretarget.vision has it


def default_detector_factory(model: str | None = None) -> tuple[DetectorFactory | None, str]:
    """MediaPipe's landmark ``model`` (full, lite; None: the default) through ``handretarget.vision.make_detector``, or
    None and why (imported here: it loads slowly)."""
    try:
        from handretarget.vision import make_detector
        from handretarget.vision.mediapipe_hands import DEFAULT_MODEL, model_complexity
    except ImportError as exc:
        return None, f"the hand detector is not installed ({exc})"
    complexity = model_complexity(model or DEFAULT_MODEL)
    return functools.partial(make_detector, "mediapipe", model_complexity=complexity), ""


def create_app(
    settings: Settings | None = None,
    *,
    robots: RobotRegistry | None = None,
    detector_factory: DetectorFactory | None | _Default = DEFAULT,
) -> FastAPI:
    settings = settings or Settings()
    logs.install(settings.token_value())  # here, so that every way of serving the app redacts its logs

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI):
        urdf_dir_before = os.environ.get(URDF_DIR_VAR)
        if settings.urdf_dir is not None:  # the config loader reads the folder from the environment
            os.environ[URDF_DIR_VAR] = str(settings.urdf_dir)
        registry = robots or RobotRegistry()
        for name in settings.preload:
            await anyio.to_thread.run_sync(registry.warm_up, name)
        if isinstance(detector_factory, _Default):
            factory, reason = default_detector_factory(settings.detector_model)
        else:
            factory, reason = detector_factory, ""
        detectors = Detectors(factory, reason=reason)
        port = settings.viewer_port
        viewer = None if port is None else await anyio.to_thread.run_sync(_viewer, port, registry)
        store = SessionStore(registry, detectors, max_sessions=settings.max_sessions, idle_s=settings.session_idle_s,
                             viewer=viewer, devices=DeviceOptions(glove=settings.glove))  # fmt: skip
        app.state.robots, app.state.detectors, app.state.sessions = registry, detectors, store
        app.state.viewer = viewer
        app.state.calibrations = CalibrationStore(settings.data_dir / "calibrations")
        recording_store = RecordingStore(settings.data_dir / "recordings")
        await anyio.to_thread.run_sync(recording_store.recover_all)  # what a killed server left open
        app.state.recordings = Recordings(recording_store, store, registry)
        async with anyio.create_task_group() as tg:
            tg.start_soon(_expire_sessions, store)
            try:
                yield
            finally:
                tg.cancel_scope.cancel()
        await anyio.to_thread.run_sync(store.close_all)  # and so stops the sessions' recordings
        await anyio.to_thread.run_sync(detectors.close)
        if viewer is not None:
            await anyio.to_thread.run_sync(viewer.close)
        if settings.urdf_dir is not None:  # the variable as it was
            if urdf_dir_before is None:
                os.environ.pop(URDF_DIR_VAR, None)
            else:
                os.environ[URDF_DIR_VAR] = urdf_dir_before

    # dependencies: the token on every route but deps.PUBLIC_PATHS. FastAPI serves its own /openapi.json, /docs,
    # /docs/oauth2-redirect and /redoc outside the dependencies; they stay open: the schema is the one published
    # in docs/, with made-up examples, and holds no data of the server's.
    app = FastAPI(
        dependencies=[Authorized],
        title="handretarget",
        summary="Human hand keypoints or camera images → robot hand joint angles (Allegro).",
        version=health.VERSION,
        lifespan=lifespan,
        generate_unique_id_function=lambda route: route.name,  # operationId = the route function's name
    )
    app.state.settings = settings
    errors.install(app)
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    for router in ROUTERS:
        app.include_router(router)
    return app


def _viewer(port: int, registry: RobotRegistry):
    """The browser viewer on ``port`` (``Settings.viewer_port``; imported here: only a server that shows one
    needs viser)."""
    from handretarget.viewer.live import LiveViewer
    from handretarget.viewer.viewer import Viewer

    viewer = LiveViewer(Viewer(port=port), lambda name: registry.get(name).config)
    log.info("viewer on %s", viewer.viewer.url)
    return viewer


async def _expire_sessions(store: SessionStore) -> None:
    period = min(30.0, max(0.05, store.idle_s / 4))
    while True:
        await anyio.sleep(period)
        await anyio.to_thread.run_sync(store.expire)
