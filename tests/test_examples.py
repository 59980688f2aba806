"""The numbered examples, each run as a user would (a subprocess from the repository root), so they never rot."""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from handretarget import Retargeter
from tests.conftest import stop_server

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "fixtures" / "synthetic_sequences.npz"
MIN_CONVERGED = 0.95  # every fixture frame converges on both paths; fewer than 95 % means the solver regressed
PRINTED = 5e-4  # example 02 prints qpos to 3 decimals


def run_example(name: str, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def figures(stdout: str) -> dict[str, str]:
    """'name: value' lines → {name: value}."""
    return dict(line.strip().split(": ", 1) for line in stdout.splitlines() if ": " in line)


def frames_in(spans: str) -> set[int]:
    """'47-69, 75' → {47, ..., 69, 75}; 'none' → set()."""
    frames: set[int] = set()
    for span in spans.split(", "):
        if span != "none":
            a, _, b = span.partition("-")
            frames.update(range(int(a), int(b or a) + 1))
    return frames


def fraction(text: str) -> float:
    done, total = map(int, text.split("/"))
    return done / total


@pytest.fixture(scope="module")
def allegro() -> Retargeter:
    return Retargeter.load("allegro_right")


@pytest.fixture(scope="module")
def motions() -> dict[str, np.ndarray]:
    with np.load(FIXTURE) as data:
        return {name: data[name] for name in ("open_close", "pinch", "wave")}


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "examples").glob("[0-9][0-9]_*.py")))
def test_help_says_the_whole_first_paragraph_of_the_docstring(name):
    first = " ".join((ROOT / "examples" / name).read_text().split('"""')[1].split("\n\n")[0].split())
    assert first.endswith(".")
    assert first in " ".join(run_example(name, "--help").split())  # argparse rewraps it; the words stay


def test_01_retarget_the_fixture_and_save(tmp_path, allegro, motions):
    out = tmp_path / "qpos.npz"
    got = figures(run_example("01_retarget_recording.py", "-o", str(out)))
    T = sum(len(kp) for kp in motions.values())
    assert int(got["frames"]) == T and int(got["joints"]) == 16
    assert fraction(got["streaming converged"]) >= MIN_CONVERGED and fraction(got["batch converged"]) >= MIN_CONVERGED
    assert got["within limits"] == "True"
    with np.load(out) as saved:
        q, names, converged = saved["qpos"], list(saved["joint_names"]), saved["converged"]
    assert q.shape == (T, 16) and names == allegro.joint_names
    assert ((q >= allegro.lower) & (q <= allegro.upper)).all() and converged.mean() >= MIN_CONVERGED
    allegro.reset()  # the saved joints are the streamed ones: the first frames, streamed here, agree
    first = np.array([allegro.retarget(kp, frame="wrist").qpos for kp in motions["open_close"][:5]])
    assert np.allclose(q[:5], first, atol=1e-9)


def test_01_reads_a_recording_given_as_a_path(tmp_path, motions):
    path = tmp_path / "rec.npz"
    np.savez(path, keypoints=motions["wave"][::4])
    got = figures(run_example("01_retarget_recording.py", str(path)))
    assert int(got["frames"]) == 30 and fraction(got["streaming converged"]) >= MIN_CONVERGED


@pytest.fixture(scope="module")
def server():
    """Base URL of ``handretarget serve`` running as a subprocess on a free 127.0.0.1 port; stopped afterwards."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    # no token, default preload; the run's own cache
    env = {k: v for k, v in os.environ.items() if not k.startswith("HANDRETARGET_") or k == "HANDRETARGET_CACHE_DIR"}
    command = [sys.executable, "-m", "handretarget.cli.main", "serve", "--port", str(port), "--log-level", "warning"]
    with open(os.devnull, "wb") as quiet:
        proc = subprocess.Popen(command, cwd=ROOT, env=env, stdout=quiet, stderr=subprocess.PIPE)
    base = f"127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 180  # a fresh clone compiles the solver kernels at start-up
        while True:
            if proc.poll() is not None:
                pytest.fail(f"the server exited ({proc.returncode}): {proc.stderr.read().decode()[-2000:]}")
            try:
                with urllib.request.urlopen(f"http://{base}/health", timeout=2) as r:
                    if json.load(r)["status"] == "ok":
                        break
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail("the server did not answer /health")
                time.sleep(0.2)
        yield base
    finally:
        stop_server(proc)
        proc.stderr.close()


def test_02_one_reply_per_message_within_the_limits(server, allegro, motions):
    stdout = run_example("02_stream_websocket.py", "--url", f"ws://{server}/v1/stream", "--frames", "10")
    with urllib.request.urlopen(f"http://{server}/v1/robots", timeout=10) as r:
        (robot,) = [b for b in json.load(r)["robots"] if b["name"] == "allegro_right"]
    lower = np.array([j["lower"] for j in robot["joints"]])
    upper = np.array([j["upper"] for j in robot["joints"]])
    rows = [
        re.fullmatch(r"seq (\d+) converged (\w+) server_ms \S+ dropped (\d+) qpos (.*)", line)
        for line in stdout.splitlines()
    ]
    assert all(rows) and [int(m[1]) for m in rows] == list(range(1, 11))
    assert all(m[2] == "True" and m[3] == "0" for m in rows)
    q = np.array([[float(v) for v in m[4].split()] for m in rows])
    assert q.shape == (10, 16) and ((q >= lower - PRINTED) & (q <= upper + PRINTED)).all()
    allegro.reset()  # sent in the wrist frame, on one connection's warm start: as streamed here
    expected = np.array([allegro.retarget(kp, frame="wrist").qpos for kp in motions["wave"][:10]])
    assert np.allclose(q, expected, atol=PRINTED)


def test_03_the_pinch_is_the_only_contact(motions):
    got = figures(run_example("03_check_in_pybullet.py"))
    assert int(got["frames"]) == len(motions["pinch"])
    count, spans = re.fullmatch(r"(\d+) \((.*)\)", got["self-collision frames"]).groups()
    frames = frames_in(spans)
    assert len(frames) == int(count) and {59, 60} <= frames <= set(range(30, 90))  # around the closed pinch
    assert [k for k in got if k.startswith("pair")] == ["pair link_3.0_tip link_15.0_tip"]  # index tip, thumb tip
    assert int(got["limit violation frames"]) == 0 and float(got["min limit margin rad"]) >= 0
    assert float(got["tracking error rad"].split()[1]) < 0.01  # median: position control follows a smooth motion
