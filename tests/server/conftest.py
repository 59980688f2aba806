"""Service fixtures: a fake hand detector, small test images, and TestClients over shared retargeters."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from fastapi.testclient import TestClient

from handretarget.server.app import create_app
from handretarget.server.registry import RobotRegistry
from handretarget.server.schemas import EXAMPLE_HAND
from handretarget.server.settings import Settings
from handretarget.vision.detector import Detection, HandDetector
from tests.conftest import shipped_configs

HAND = np.asarray(EXAMPLE_HAND)  # (21, 3) a right hand, open, metres, human wrist frame
SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "fixtures"
VIDEO = SHARED / "human_hand_video.mp4"
TOKEN = "test-token-0123456789abcdef"


class FakeDetector(HandDetector):
    """Sees ``HAND`` in a bright image (mean > 127) and no hand in a dark one; sleeps ``delay`` s per image."""

    def __init__(self, *, static_image_mode: bool = False, mirrored: bool = False, delay: float = 0.0):
        super().__init__(mirrored=mirrored)
        self.static_image_mode, self.delay = static_image_mode, delay
        self.calls, self.closed = 0, False
        self.shapes: list[tuple[int, ...]] = []  # of every image it was given

    def detect(self, image_rgb: np.ndarray) -> Detection | None:
        self.calls += 1
        self.shapes.append(image_rgb.shape)
        if self.delay:
            time.sleep(self.delay)
        if image_rgb.mean() < 128:
            return None
        height, width = image_rgb.shape[:2]
        p_image = np.clip(0.5 + HAND * [2.0, 2.0, 1.0], 0, 1)
        return Detection(p_world=HAND.copy(), p_image=p_image, handedness="right", score=0.9,
                         image_size=(width, height))

    def close(self) -> None:
        self.closed = True


class FakeFactory:
    """The ``detector_factory`` of a test app; ``made`` holds every detector it built."""

    def __init__(self, delay: float = 0.0):
        self.delay = delay
        self.made: list[FakeDetector] = []

    def __call__(self, *, static_image_mode: bool, mirrored: bool) -> FakeDetector:
        d = FakeDetector(static_image_mode=static_image_mode, mirrored=mirrored, delay=self.delay)
        self.made.append(d)
        return d


def encode(rgb: np.ndarray, ext: str = ".jpg") -> bytes:
    ok, buf = cv2.imencode(ext, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"cv2.imencode({ext}) failed")
    return buf.tobytes()


@pytest.fixture(scope="session")
def hand_jpeg() -> bytes:
    return encode(np.full((48, 64, 3), 200, np.uint8))


@pytest.fixture(scope="session")
def empty_jpeg() -> bytes:
    return encode(np.full((48, 64, 3), 20, np.uint8))


@pytest.fixture(scope="session")
def robots() -> RobotRegistry:
    """The real configs, built once for the whole run (warm-up loads the compiled kernels)."""
    registry = RobotRegistry()
    for name in shipped_configs():  # not the hands whose URDF the user brings: not here
        registry.warm_up(name)
    return registry


@pytest.fixture
def factory() -> FakeFactory:
    return FakeFactory()


@pytest.fixture
def make_client(robots, factory, tmp_path):
    """``make_client(robots=..., detector_factory=..., **settings)`` → a started TestClient, closed after; what
    it stores goes to a temporary ``data_dir``."""
    clients = []

    def make(*, robots=robots, detector_factory=factory, **settings) -> TestClient:
        settings.setdefault("preload", ())
        settings.setdefault("data_dir", tmp_path / "server-data")
        app = create_app(Settings(**settings), robots=robots, detector_factory=detector_factory)
        client = TestClient(app)
        client.__enter__()
        clients.append(client)
        return client

    yield make
    for client in clients:
        client.__exit__(None, None, None)


@pytest.fixture
def client(make_client) -> TestClient:
    return make_client()


@pytest.fixture(scope="session")
def hand() -> np.ndarray:
    return HAND.copy()


@pytest.fixture(scope="session")
def encode_image():
    return encode


@pytest.fixture(scope="session")
def make_factory():
    """``make_factory(delay=s)`` → a FakeFactory whose detectors sleep ``delay`` s per image."""
    return FakeFactory


@pytest.fixture(scope="session")
def token() -> str:
    return TOKEN


@pytest.fixture(scope="session")
def video_path():
    return VIDEO
