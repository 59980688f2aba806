"""The exoskeleton's UDP path: frame layouts round-trip, the relay turns frames into joint angles on another
socket, bad datagrams are dropped and counted; and the ``handretarget exo`` command end to end."""

import json
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.human.exoskeleton.udp_input import PACKET, decode_frame, encode_frame
from handretarget.retarget.mappers import load_mapper
from handretarget.teleop.exo_relay import FrameListener, SweepRecorder, UdpRelay
from handretarget.teleop.udp import decode_binary


def as_quaternions(T: np.ndarray) -> np.ndarray:
    """(3, 4, 4) → (3, 7) x y z qw qx qy qz (rotations here have trace > −1)."""
    out = []
    for R, p in zip(T[:, :3, :3], T[:, :3, 3], strict=True):
        w = np.sqrt(max(1.0 + np.trace(R), 1e-12)) / 2.0
        x, y, z = (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
        out.append([*p, w, x, y, z])
    return np.array(out)


@pytest.fixture(scope="module")
def operator() -> SimulatedOperator:
    return SimulatedOperator(2)


@pytest.fixture(scope="module")
def calibration(operator):
    return calibrate({d: operator.sweep(d, 90.0) for d in TRACKED})


@pytest.fixture(scope="module")
def frame(operator) -> np.ndarray:
    motion = operator.motion(1)
    return operator.frames(motion)[0]  # (3, 4, 4)


@pytest.mark.parametrize("fmt", ["json", "binary"])
def test_frame_layouts_round_trip(frame, fmt: str) -> None:
    data = encode_frame(5, 0.25, as_quaternions(frame), fmt)
    assert fmt == "json" or len(data) == PACKET.size == 184
    got = decode_frame(data)
    assert (got.seq, got.t) == (5, 0.25)
    np.testing.assert_allclose(got.T_W_EE, frame, atol=1e-12)


@pytest.mark.parametrize(
    ("data", "match"),
    [(b"HREX" + bytes(10), "14 bytes"), (b"{bad", "neither an HREX frame nor JSON"),
     (json.dumps({"seq": 1, "t": 0.0, "poses": [[0.0] * 7] * 3}).encode(), "unit norm"),
     (b'{"seq": 1e400, "t": 0, "poses": []}', "neither an HREX frame"), (b"[" * 60000, "neither an HREX frame")],
    ids=["short", "not_json", "not_rigid", "huge_seq", "deep_nesting"],
)  # fmt: skip
def test_bad_datagrams_name_the_problem(data: bytes, match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        decode_frame(data)


def test_the_listener_survives_a_frame_its_handler_fails_on(frame) -> None:
    calls = []

    def handler(f):
        calls.append(f.seq)
        if f.seq == 1:
            raise RuntimeError("a bug in the handler")

    with FrameListener(("127.0.0.1", 0), handler) as listener:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for seq in (1, 2):
            tx.sendto(encode_frame(seq, 0.0, as_quaternions(frame), "json"), listener.address)
        tx.close()
        deadline = time.monotonic() + 5
        while len(calls) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert calls == [1, 2] and (listener.received, listener.dropped) == (1, 1)


def test_the_relay_sends_the_reconstructed_angles(calibration, frame, listener) -> None:
    expected = Reconstructor(calibration).joint_angles(frame).joint_angles[0]
    out = listener.getsockname()
    with UdpRelay(Reconstructor(calibration), ("127.0.0.1", 0), out, rate_hz=200.0, fmt="binary") as relay:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        tx.sendto(b"junk", relay.address)
        tx.sendto(encode_frame(3, 1.0, as_quaternions(frame), "binary"), relay.address)
        seq, t, q = decode_binary(listener.recv(4096))
        tx.close()
    assert (seq, t) == (3, 1.0) and relay.received == 1 and relay.dropped == 1
    np.testing.assert_allclose(q, expected, atol=1e-9)


def test_with_a_mapper_the_relay_sends_robot_commands(calibration, frame, listener) -> None:
    mapper = load_mapper("allegro_right_hybrid")
    expected = mapper.new_session().retarget(Reconstructor(calibration).state(frame)).qpos
    with UdpRelay(Reconstructor(calibration), ("127.0.0.1", 0), listener.getsockname(), fmt="json",
                  mapper=mapper) as relay:  # fmt: skip
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        tx.sendto(encode_frame(7, 2.0, as_quaternions(frame), "json"), relay.address)
        packet = json.loads(listener.recv(65536))
        tx.close()
    assert packet["seq"] == 7 and packet["joint_names"] == mapper.joint_names
    np.testing.assert_allclose(packet["qpos"], expected, atol=1e-9)


def test_the_exo_command_relays_until_its_time_is_up(calibration, frame, listener, tmp_path) -> None:
    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps(calibration.to_json()))
    port = listener.getsockname()[1]
    proc = subprocess.Popen(
        [sys.executable, "-m", "handretarget.cli.main", "exo", str(cal), "--listen", "127.0.0.1:0", "--udp",
         f"127.0.0.1:{port}", "--seconds", "3"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        line = proc.stderr.readline()
        assert "listening on 127.0.0.1:" in line, line
        relay_port = int(line.split("listening on 127.0.0.1:")[1].split(",")[0])
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        tx.sendto(encode_frame(1, 0.5, as_quaternions(frame), "json"), ("127.0.0.1", relay_port))
        packet = json.loads(listener.recv(65536))
        tx.close()
        out, _ = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert packet["seq"] == 1 and len(packet["qpos"]) == 20 and packet["joint_names"][0] == "thumb_cmc_abd"
    assert json.loads(out) == {"received": 1, "dropped": 0}
    assert proc.returncode == 0  # it ended by itself when --seconds ran out


def test_a_recorded_calibration_motion_calibrates_like_its_positions(operator) -> None:
    n = 40
    sweep = np.zeros((n, 4))
    sweep[:, 1] = np.radians(np.linspace(0.0, 90.0, n))
    frames = np.stack([operator.tips(d, sweep) for d in TRACKED], 1)  # every finger swept at once
    with SweepRecorder(("127.0.0.1", 0)) as recorder:
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for i, f in enumerate(frames):
            tx.sendto(encode_frame(i, i / 100, as_quaternions(f), "binary"), recorder.address)
            time.sleep(0.002)  # loopback keeps order; the pause keeps the receive buffer from overflowing
        tx.close()
        deadline = time.monotonic() + 5
        while recorder.received < n and time.monotonic() < deadline:
            time.sleep(0.01)
    arcs = recorder.arcs()
    assert recorder.received == n and arcs["index"].shape == (n, 3)
    expected = calibrate({d: frames[:, k, :3, 3] for k, d in enumerate(TRACKED)}).to_json()
    got = calibrate(arcs).to_json()
    for d in TRACKED:
        np.testing.assert_allclose(got["fingers"][d]["T_W_B"], expected["fingers"][d]["T_W_B"], atol=1e-9)
