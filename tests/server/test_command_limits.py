"""Commands over the WebSocket stay within each robot's velocity limits: the shared recording at 30 fps,
streamed with the client's timestamps, and back-to-back without any (then the server's arrival times count)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handretarget.retarget.limiter import steps_over
from handretarget.retarget.mappers import load_mapper

FRAMES = 240


@pytest.mark.parametrize("robot", ["allegro_right", "allegro_right_joint", "three_finger"])
def test_the_recording_over_the_websocket_is_commanded_within_its_limits(client, robot, shared_trajectory) -> None:
    hands, t = shared_trajectory[:FRAMES], np.arange(FRAMES) / 30
    with client.websocket_connect(f"/v1/stream?robot={robot}") as ws:
        q = []
        for k, (p, tk) in enumerate(zip(hands, t, strict=True)):
            ws.send_text(json.dumps({"type": "keypoints", "keypoints": p.tolist(), "frame": "wrist", "seq": k,
                                     "t": tk}))  # fmt: skip
            q.append(json.loads(ws.receive_text())["qpos"])
    m = load_mapper(robot)
    v_max = m.velocity_limits[0]
    solved = m.retarget_batch(hands, frame="wrist", sequence=True).qpos
    assert steps_over(solved, t, v_max).sum() > 10  # the solver alone jumps: there is something to limit
    assert not steps_over(np.array(q), t, v_max).any()


def test_without_timestamps_the_arrival_times_count(client, shared_trajectory) -> None:
    """Sent back to back (far faster than 30 fps) with no t: every step is within v · max_step_s, and the
    command lags the hand (here it cannot keep up with frames arriving a few ms apart)."""
    m = load_mapper("allegro_right")
    hands = shared_trajectory[:60]
    with client.websocket_connect("/v1/stream?robot=allegro_right") as ws:
        q = []
        for k, p in enumerate(hands):
            ws.send_text(json.dumps({"type": "keypoints", "keypoints": p.tolist(), "frame": "wrist", "seq": k}))
            q.append(json.loads(ws.receive_text())["qpos"])
    steps = np.abs(np.diff(np.array(q), axis=0))
    assert (steps <= m.velocity_limits[0] * m.config.limits.max_step_s + 1e-12).all()
    with_t = m.new_session()
    at_30 = np.array([with_t.retarget(p, frame="wrist", timestamp=k / 30).qpos for k, p in enumerate(hands)])
    assert np.abs(np.diff(np.array(q), axis=0)).sum() < np.abs(np.diff(at_30, axis=0)).sum()
