"""The recorded video through the service with the real MediaPipe detector: /v1/frames on a session, and
the WebSocket with binary frames. Skips where ../shared or the MediaPipe factory is absent."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from fastapi.testclient import TestClient

from handretarget.server.app import create_app, default_detector_factory
from handretarget.server.settings import Settings

STEP = 10  # every 10th frame of the 621


@pytest.fixture(scope="module")
def jpeg_frames(video_path) -> list[bytes]:
    if not video_path.is_file():
        pytest.skip(f"shared video absent: {video_path}")
    if default_detector_factory()[0] is None:
        pytest.skip(f"no MediaPipe factory in handretarget.vision yet: {default_detector_factory()[1]}")
    cap = cv2.VideoCapture(str(video_path))
    frames, i = [], 0
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        if i % STEP == 0:
            frames.append(cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes())
        i += 1
    cap.release()
    assert len(frames) == -(-621 // STEP)
    return frames


@pytest.fixture(scope="module")
def live_client(robots):
    with TestClient(create_app(Settings(preload=()), robots=robots)) as client:  # the default (MediaPipe) factory
        yield client


def check(name: str, results: list[dict], robots) -> None:
    r = robots.get("allegro_right")
    with_hand = [x for x in results if x["hand"] is not None]
    q = np.array([x["qpos"] for x in with_hand])
    share = len(with_hand) / len(results)
    jitter = float(np.abs(q[2:] - 2 * q[1:-1] + q[:-2]).mean())
    print(f"\n{name}: {len(with_hand)}/{len(results)} frames with a hand; mean |Δ²q| {jitter:.4f} rad (every {STEP}th)")
    assert share >= 0.95
    assert all(x["hand"]["handedness"] == "right" for x in with_hand)
    assert np.all(q >= r.lower - 1e-9) and np.all(q <= r.upper + 1e-9)


def test_video_through_frames_with_a_session(live_client, jpeg_frames, robots):
    sid = live_client.post("/v1/sessions", json={"robot": "allegro_right"}).json()["session"]
    results = []
    for seq, data in enumerate(jpeg_frames):
        url = f"/v1/frames?session={sid}&seq={seq}"
        r = live_client.post(url, content=data, headers={"content-type": "image/jpeg"})
        assert r.status_code == 200 and r.json()["seq"] == seq
        results.append(r.json())
    live_client.delete(f"/v1/sessions/{sid}")
    check("POST /v1/frames", results, robots)


def test_video_through_the_websocket(live_client, jpeg_frames, robots):
    results = []
    with live_client.websocket_connect("/v1/stream") as ws:
        for data in jpeg_frames:  # one at a time, as a camera at the detector's pace: nothing dropped
            ws.send_bytes(data)
            results.append(json.loads(ws.receive_text()))
    assert [x["seq"] for x in results] == list(range(1, len(jpeg_frames) + 1))
    assert results[-1]["dropped"] == 0
    check("WebSocket", results, robots)
