"""``handretarget live``: a video file as the camera → UDP packets in the documented layout, and one recording."""

from __future__ import annotations

import json
import socket
import threading
from pathlib import Path

import numpy as np
import pytest

from handretarget.record import RecordingStore
from handretarget.teleop.udp import decode_binary
from tests.cli.running import run_main

VIDEO = Path(__file__).resolve().parents[2] / ".." / "shared" / "fixtures" / "human_hand_video.mp4"
N_FRAMES = 40


class _Receiver:
    """A UDP socket on 127.0.0.1 collecting every datagram in a thread, so none is lost to a full buffer."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.packets: list[bytes] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            try:
                self.packets.append(self.sock.recv(65536))
            except TimeoutError:  # quiet for 50 ms: done once asked to stop (the buffer is drained)
                if self._stop.is_set():
                    return

    def close(self) -> list[bytes]:
        self._stop.set()
        self._thread.join()
        self.sock.close()
        return self.packets


@pytest.fixture(scope="module")
def live(tmp_path_factory) -> tuple[Path, dict, list[bytes]]:
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    root = tmp_path_factory.mktemp("live")
    receiver = _Receiver()
    try:
        code, out, err = run_main("live", "--camera", VIDEO, "--config", "allegro_right", "--udp",
                              f"127.0.0.1:{receiver.port}", "--udp-format", "binary", "--udp-rate", "100",
                              "--record", root, "--task", "wave", "--max-frames", N_FRAMES, "--view", 0)  # fmt: skip
    finally:
        packets = receiver.close()
    assert code == 0, err
    assert len(out.splitlines()) == 1
    return root, json.loads(out), packets


def test_summary_counts_the_frames(live):
    _, summary, packets = live
    assert (summary["frames"], summary["stopped_by"]) == (N_FRAMES, "max-frames")
    assert N_FRAMES - 1 <= summary["detected"] <= N_FRAMES  # MediaPipe sees the hand in (nearly) every frame
    assert N_FRAMES - 1 <= summary["retargeted"] <= summary["detected"]
    assert summary["fps"] > 0
    assert 1 <= summary["viewer_frames"] <= N_FRAMES  # the viewer drew the newest frames, skipping none it had time for
    # loopback, read in a thread; a busy machine can still overflow the socket's buffer (rmem_max caps it)
    assert 0 < len(packets) <= summary["udp_packets"]


def test_the_recording_has_one_closed_episode_of_every_frame(live):
    root, summary, _ = live
    store = RecordingStore(root)
    info = store.info(summary["recording"])
    assert (info.frames, info.stopped_by, len(info.episodes)) == (N_FRAMES, "stop", 1)
    (episode,) = info.to_json()["episodes"]
    assert (episode["task"], episode["closed_by"], episode["frames"]) == ("wave", "stop", N_FRAMES)
    with store.reader(summary["recording"]) as rec:
        frames = list(rec.frames(0))
    assert [f.client_seq for f in frames] == list(range(N_FRAMES))
    assert all(f.image and f.image_size == (1280, 720) for f in frames)
    assert sum(f.qpos is not None for f in frames) == summary["retargeted"]


def test_udp_packets_carry_the_recorded_commands(live):
    root, summary, packets = live
    with RecordingStore(root).reader(summary["recording"]) as rec:
        qpos = {f.client_seq: f.qpos for f in rec.frames(0) if f.qpos is not None}
    decoded = [decode_binary(p) for p in packets]
    seqs = [seq for seq, _, _ in decoded]
    assert seqs == sorted(seqs)  # the newest command wins; never an older one after it
    assert seqs[-1] == max(qpos)  # the last command sent is the last frame's
    for seq, t, q in decoded:
        assert q.tobytes() == qpos[seq].tobytes()  # bit for bit what was recorded for that frame
        assert t == pytest.approx(seq / 30)
    assert len(set(seqs)) > N_FRAMES // 2  # one command per frame, not one for the whole run


def test_a_camera_that_cannot_be_opened_exits_2(tmp_path):
    code, out, err = run_main("live", "--camera", tmp_path / "missing.mp4", "--record", tmp_path / "rec")
    assert code == 2 and out == ""
    assert err.startswith("handretarget: error: camera") and "no such file" in err
    assert not (tmp_path / "rec").exists()
    (tmp_path / "bad.mp4").write_bytes(b"not a video")
    code, _, err = run_main("live", "--camera", tmp_path / "bad.mp4")
    assert code == 2 and "cannot be opened" in err


def test_json_packets_decode_as_documented(tmp_path):
    """The default layout: ``{"seq", "t", "joint_names", "qpos"}``, one datagram each."""
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    receiver = _Receiver()
    try:
        code, out, err = run_main("live", "--camera", VIDEO, "--udp", f"127.0.0.1:{receiver.port}", "--max-frames", 5)
    finally:
        packets = receiver.close()
    assert code == 0, err
    summary = json.loads(out)
    assert summary["recording"] is None and 0 < len(packets) <= summary["udp_packets"]
    assert summary["viewer_frames"] is None  # no --view, no viewer
    message = json.loads(packets[-1])
    assert set(message) == {"seq", "t", "joint_names", "qpos"}
    assert len(message["qpos"]) == len(message["joint_names"]) == 16 and np.isfinite(message["qpos"]).all()
    assert message["seq"] == 4


def test_ctrl_c_closes_the_episode_at_the_last_frame(tmp_path, monkeypatch):
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    from handretarget.vision.camera import Camera

    frames = Camera.frames

    def interrupted(self, max_frames=None):
        for i, rgb in enumerate(frames(self, max_frames)):
            if i == 6:
                raise KeyboardInterrupt  # what Ctrl-C raises in the capture loop
            yield rgb

    monkeypatch.setattr(Camera, "frames", interrupted)
    code, out, err = run_main("live", "--camera", VIDEO, "--record", tmp_path)
    assert code == 0, err
    summary = json.loads(out)
    assert (summary["frames"], summary["stopped_by"], summary["udp_packets"]) == (6, "interrupt", None)
    (episode,) = RecordingStore(tmp_path).info(summary["recording"]).to_json()["episodes"]
    assert (episode["closed_by"], episode["frames"]) == ("stop", 6)


def test_a_storage_error_without_a_recording_is_reported_as_itself(tmp_path, monkeypatch):
    """Without --record there is no recording to abandon: the error is the one raised, exit 2, not a crash."""
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    from handretarget.errors import StorageError
    from handretarget.vision.camera import Camera

    def failing(self, max_frames=None):
        raise StorageError("cache: cannot write here")
        yield  # a generator, as Camera.frames is

    monkeypatch.setattr(Camera, "frames", failing)
    code, out, err = run_main("live", "--camera", VIDEO)
    assert (code, out) == (2, "")
    assert "cache: cannot write here" in err
