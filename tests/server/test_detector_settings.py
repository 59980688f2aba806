"""The detector model and the JPEG decode size a server runs with: from its settings to the detectors it
builds (pooled and tracking alike) and to the images they are given."""

from __future__ import annotations

import numpy as np
import pytest

import handretarget.vision
from handretarget.server.app import DEFAULT
from tests.server.conftest import FakeDetector, encode


@pytest.fixture
def made(monkeypatch) -> list[tuple[str, dict]]:
    """What ``handretarget.vision.make_detector`` was asked for, by the server's default
    factory; fakes, not MediaPipe."""
    calls = []

    def make_detector(kind, **options):
        calls.append((kind, options))
        return FakeDetector(static_image_mode=options["static_image_mode"], mirrored=options["mirrored"])

    monkeypatch.setattr(handretarget.vision, "make_detector", make_detector)
    return calls


@pytest.mark.parametrize(("model", "complexity"), [("lite", 0), ("full", 1)])
def test_the_default_factory_builds_the_configured_model_for_pool_and_streams(
    make_client, made, hand_jpeg, model, complexity
):
    client = make_client(detector_factory=DEFAULT, detector_model=model)
    r = client.post("/v1/frames", content=hand_jpeg, headers={"content-type": "image/jpeg"})
    assert r.status_code == 200 and r.json()["hand"] is not None
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_bytes(hand_jpeg)
        assert ws.receive_json()["hand"] is not None
    assert made == [
        ("mediapipe", {"model_complexity": complexity, "static_image_mode": True, "mirrored": False}),
        ("mediapipe", {"model_complexity": complexity, "static_image_mode": False, "mirrored": False}),
    ]


def test_without_a_setting_the_full_model_is_built(make_client, made, hand_jpeg):
    client = make_client(detector_factory=DEFAULT)
    client.post("/v1/frames", content=hand_jpeg, headers={"content-type": "image/jpeg"})
    assert [options["model_complexity"] for _, options in made] == [1]


@pytest.mark.parametrize(("min_side", "shape"), [(None, (360, 640, 3)), (180, (180, 320, 3)), (720, (720, 1280, 3))])
def test_decode_min_side_sets_the_scale_the_detector_sees(make_client, factory, min_side, shape):
    """A 1280×720 JPEG: half scale by default, a quarter at 180, full size at 720; the answer keeps its size."""
    jpeg = encode(np.full((720, 1280, 3), 200, np.uint8))
    settings = {} if min_side is None else {"decode_min_side": min_side}
    client = make_client(**settings)
    r = client.post("/v1/frames", content=jpeg, headers={"content-type": "image/jpeg"})
    with client.websocket_connect("/v1/stream") as ws:
        ws.send_bytes(jpeg)
        streamed = ws.receive_json()
    assert r.status_code == 200 and r.json()["hand"]["image_size"] == [1280, 720]
    assert streamed["hand"]["image_size"] == [1280, 720]
    assert [d.shapes for d in factory.made] == [[shape], [shape]]  # the pooled detector, then the stream's
