"""The viewer in a real headless Chromium: the page loads, the hand is drawn (pixels differ from the empty
scene), and the picture changes when the streamed command changes."""

from __future__ import annotations

import time

import cv2
import numpy as np

from handretarget.record import FrameRecord, HumanInput, SolverStatus
from handretarget.viewer.live import LiveViewer
from tests.browser import changed_fraction, stable, wait_for


def _record(q, keypoints, image=None) -> FrameRecord:
    jpeg = None if image is None else cv2.imencode(".jpg", image)[1].tobytes()
    return FrameRecord(timestamp=time.time(), client_seq=7, image=jpeg, image_size=(64, 48),
                       human=HumanInput(kind="keypoints", values=keypoints, frame="wrist"), qpos=np.asarray(q, float),
                       solver=SolverStatus(converged=True, cost=1e-3, iterations=4, ms=0.3))  # fmt: skip


def _wait_drawn(live: LiveViewer, n: int, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while live.drawn < n:
        assert time.monotonic() < deadline, f"the viewer drew {live.drawn} frames, expected {n}"
        time.sleep(0.05)


def test_a_live_stream_draws_the_hand_and_follows_the_command(browser, blank_scene, viewer, allegro,
                                                              synthetic_sequences):  # fmt: skip
    live = LiveViewer(viewer, lambda name: allegro)
    try:
        browser.get(viewer.url)
        n = len(allegro.joint_names)
        live.publish(allegro.name, _record(np.zeros(n), synthetic_sequences["pinch"][0]), "test stream")
        _wait_drawn(live, 1)
        # the page may still be connecting: wait until the robot and the human hand are on screen
        wait_for(browser, lambda scene: changed_fraction(scene, blank_scene) > 0.01)
        open_hand = stable(browser)
        assert changed_fraction(open_hand, blank_scene) > 0.01
        bent = np.zeros(n)
        bent[[1, 2, 3, 5, 6, 7, 9, 10, 11]] = 1.2  # three fingers curled
        image = np.full((48, 64, 3), (30, 160, 220), np.uint8)
        live.publish(allegro.name, _record(bent, synthetic_sequences["pinch"][0], image), "test stream")
        _wait_drawn(live, 2)
        wait_for(browser, lambda scene: changed_fraction(scene, open_hand) > 0.002)  # the fingers moved on screen
        np.testing.assert_array_equal(viewer.q_shown, bent)
        assert "test stream" in viewer._caption.content and "converged" in viewer._caption.content
        assert viewer._image.visible
    finally:
        live.close()


def test_latest_frame_wins(viewer, allegro, synthetic_sequences):
    """A burst of frames faster than the viewer draws: it ends on the last, having skipped some."""
    live = LiveViewer(viewer, lambda name: allegro, max_fps=20)
    try:
        n = len(allegro.joint_names)
        qs = [np.full(n, 0.01 * k) for k in range(200)]
        for q in qs:
            live.publish(allegro.name, _record(q, synthetic_sequences["pinch"][0]), "burst")
        deadline = time.monotonic() + 20
        while viewer.q_shown is None or not np.array_equal(viewer.q_shown, qs[-1]):
            assert time.monotonic() < deadline, "the last frame was never drawn"
            time.sleep(0.05)
        assert live.drawn < len(qs)
    finally:
        live.close()
