"""A real server killed mid-episode (SIGKILL, a subprocess on a free 127.0.0.1 port) and started again on the
same data directory: every frame the client was answered is in the recording, once, in order, and the
episode is closed as recovered at its last frame."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import numpy as np
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from handretarget.record import RecordingStore
from tests.conftest import free_port, start_server, stop_server

REPO_ROOT = Path(__file__).resolve().parents[2]
KILL_AFTER = 40  # answers received before the kill
MAX_FRAMES = 2000  # the sender's bound, should the kill never come


def _serve(data_dir: Path, log) -> tuple[subprocess.Popen, str]:
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("HANDRETARGET_")}
    env["HANDRETARGET_DATA_DIR"] = str(data_dir)
    command = [sys.executable, "-m", "handretarget.cli.main", "serve", "--port", str(port), "--log-level", "warning"]
    return start_server(command, log, env=env, cwd=REPO_ROOT, port=port), f"127.0.0.1:{port}"


_stop = stop_server


def test_a_killed_server_keeps_every_answered_frame_once_and_recovers_the_episode(tmp_path, hand):
    data = tmp_path / "data"
    with open(tmp_path / "server.log", "wb") as log:
        proc, base = _serve(data, log)
        try:
            session = httpx.post(f"http://{base}/v1/sessions", json={}).json()["session"]
            r = httpx.post(f"http://{base}/v1/recordings", json={"session": session, "task": "until killed"})
            assert r.status_code == 201, r.text
            recording_id = r.json()["id"]
            answers: dict[int, list[float]] = {}
            with connect(f"ws://{base}/v1/stream?session={session}", compression=None) as ws:

                def send() -> None:
                    try:
                        for seq in range(1, MAX_FRAMES + 1):
                            message = {"type": "keypoints", "keypoints": (hand + 1e-4 * np.sin(seq)).tolist(),
                                       "seq": seq, "t": seq / 30, "frame": "wrist"}  # fmt: skip
                            ws.send(json.dumps(message))
                            time.sleep(0.002)
                    except ConnectionClosed:
                        pass

                sender = threading.Thread(target=send, daemon=True)
                sender.start()
                try:
                    while True:
                        m = json.loads(ws.recv(timeout=30))
                        assert m["type"] == "result", m
                        answers[m["seq"]] = m["qpos"]
                        if len(answers) == KILL_AFTER:
                            os.kill(proc.pid, signal.SIGKILL)  # frames still in flight, the episode open
                except ConnectionClosed:
                    pass
                sender.join(timeout=30)
            proc.wait(timeout=30)
            assert proc.returncode == -signal.SIGKILL
        finally:
            _stop(proc)

        proc, base = _serve(data, log)  # the same data directory: its start recovers what the kill left open
        try:
            got = httpx.get(f"http://{base}/v1/recordings/{recording_id}").json()
        finally:
            _stop(proc)

    assert len(answers) >= KILL_AFTER
    (episode,) = got["episodes"]
    assert got["state"] == "stopped" and got["stopped_by"] == "recovered"
    assert episode["closed_by"] == "recovered" and episode["frames"] == got["frames"]
    with RecordingStore(data / "recordings").reader(recording_id) as rec:
        frames = list(rec.frames(0))
    recorded = [f.client_seq for f in frames]
    assert [f.seq for f in frames] == list(range(len(frames)))
    assert recorded == sorted(set(recorded))  # in order, none twice
    assert set(answers) <= set(recorded)  # every answered frame is on disk
    for f in frames:
        if f.client_seq in answers:
            assert f.qpos.tolist() == answers[f.client_seq]
    assert episode["closed"] == frames[-1].timestamp
