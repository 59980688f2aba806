"""``handretarget serve --viewer-port``: the streams' frames reach the browser viewer, the newest drawn;
without the setting there is no viewer and nothing is built for it."""

from __future__ import annotations

import time

import numpy as np

from handretarget.cli.serve_cmd import add_parser
from tests.browser import changed_fraction, wait_for


def kp_message(hand, seq) -> dict:
    return {"type": "keypoints", "keypoints": hand.tolist(), "seq": seq, "t": seq / 30, "frame": "wrist"}


def _wait_shown(viewer, q, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while viewer.q_shown is None or not np.allclose(viewer.q_shown, q, atol=0, rtol=0):
        assert time.monotonic() < deadline, f"the viewer shows {viewer.q_shown}, not the last answer {q}"
        time.sleep(0.05)


def test_stream_frames_reach_the_viewer(make_client, hand, browser, blank_scene):
    client = make_client(viewer_port=0)
    live = client.app.state.viewer
    assert live is not None and live.viewer.port > 0
    browser.get(live.viewer.url)
    with client.websocket_connect("/v1/stream") as ws:
        answers = []
        for seq in range(5):
            ws.send_json(kp_message(hand * (1 + 0.02 * seq), seq))
            answers.append(ws.receive_json()["qpos"])
    _wait_shown(live.viewer, answers[-1])
    assert "websocket" in live.viewer._caption.content and "frame 4" in live.viewer._caption.content
    wait_for(browser, lambda scene: changed_fraction(scene, blank_scene) > 0.01)  # the robot and keypoints drawn
    session = client.post("/v1/sessions", json={}).json()["session"]
    answer = client.post("/v1/retarget", json={"keypoints": (hand * 0.9).tolist(), "frame": "wrist",
                                               "session": session}).json()  # fmt: skip
    _wait_shown(live.viewer, answer["qpos"])
    assert f"session {session[:8]}" in live.viewer._caption.content


def test_no_viewer_unless_asked(client):
    assert client.app.state.viewer is None


def test_serve_takes_a_viewer_port():
    import argparse

    sub = argparse.ArgumentParser().add_subparsers()
    add_parser(sub)
    parser = sub.choices["serve"]
    assert parser.parse_args(["--viewer-port", "8080"]).viewer_port == 8080
    assert parser.parse_args([]).viewer_port is None
