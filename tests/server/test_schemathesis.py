"""Property-based requests from the app's own OpenAPI schema (schemathesis, in-process over ASGI): whatever
the schema lets a client send, and a lot it does not, the service never answers 5xx.

A bounded run (25 examples per operation); README gives the command for a long run against a live server.
The schema is loaded at import (``schemathesis.pytest.from_fixture`` trips over pytest 9's node ids), so the
app is built here and a module fixture runs its lifespan around the tests.
"""

from __future__ import annotations

import tempfile

import numpy as np
import pytest
import schemathesis
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error

from handretarget.server.app import create_app
from handretarget.server.schemas import EXAMPLE_HAND
from handretarget.server.settings import Settings
from handretarget.vision.detector import Detection, HandDetector


class _Detector(HandDetector):
    """A hand in every image (the shared fake lives in conftest, which a module-level app cannot reach)."""

    def __init__(self, *, static_image_mode: bool = True, mirrored: bool = False):
        super().__init__(mirrored=mirrored)

    def detect(self, image_rgb):
        p = np.asarray(EXAMPLE_HAND)
        return Detection(p_world=p, p_image=p + 0.5, handedness="right", score=1.0,
                         image_size=(image_rgb.shape[1], image_rgb.shape[0]))

    def close(self) -> None:
        pass


# what the generated requests store (calibrations) goes to a directory removed at exit, not the user's home
_DATA = tempfile.TemporaryDirectory(prefix="handretarget-schemathesis-")
app = create_app(Settings(preload=(), max_sessions=16, data_dir=_DATA.name), detector_factory=_Detector)
schema = schemathesis.openapi.from_asgi("/openapi.json", app)


@pytest.fixture(scope="module", autouse=True)
def _started():
    with TestClient(app):  # the lifespan builds app.state; schemathesis then calls the started app
        yield


@schema.parametrize()
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_server_errors(case):
    case.call_and_validate(checks=[not_a_server_error])
