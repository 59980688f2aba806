"""``handretarget view FILE.npz``: a trajectory played, paused and scrubbed; bad files refused by name."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from handretarget.cli.main import main
from handretarget.errors import InvalidInput
from handretarget.viewer.playback import Playback, read_trajectory
from tests.browser import changed_fraction, wait_for


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory, load_retargeter, synthetic_sequences):
    """An npz as ``handretarget video`` writes one: the pinch sequence, retargeted; NaN rows before a hand."""
    r = load_retargeter("allegro_right")
    keypoints = synthetic_sequences["pinch"][::4]  # 30 frames
    qpos = r.retarget_batch(keypoints, frame="wrist").qpos
    qpos[0] = np.nan  # as before the first detection
    path = tmp_path_factory.mktemp("view") / "pinch.npz"
    np.savez(path, qpos=qpos, joint_names=np.array(r.joint_names), keypoints_world=keypoints, fps=np.float64(15))
    return path, qpos


def test_seek_shows_each_frame_and_play_advances(viewer, allegro, trajectory):
    path, qpos = trajectory
    traj = read_trajectory(path, allegro.joint_names)
    assert traj["fps"] == 15 and traj["keypoints"].shape == (30, 21, 3)
    playback = Playback(viewer, allegro, traj["qpos"], keypoints=traj["keypoints"], fps=traj["fps"], name="pinch")
    try:
        assert viewer.q_shown is None  # frame 0 has no command yet
        for t in (5, 29, 12):
            playback.seek(t)
            np.testing.assert_array_equal(viewer.q_shown, qpos[t])
            assert playback._slider.value == t and f"frame {t + 1}/30" in viewer._caption.content
        playback._slider.value = 20  # what a drag of the slider in the browser sets
        deadline = time.monotonic() + 10
        while playback.t != 20:
            assert time.monotonic() < deadline, "the slider did not move the playback"
            time.sleep(0.02)
        playback.play()
        deadline = time.monotonic() + 20
        while playback.t in (20,) or playback.t < 24:
            assert time.monotonic() < deadline, f"playing did not advance (at frame {playback.t})"
            time.sleep(0.02)
        playback.pause()
        time.sleep(0.3)
        held = playback.t
        time.sleep(0.5)
        assert playback.t == held and playback._button.label == "Play"
    finally:
        playback.close()


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        ({"cost": np.zeros(3)}, "no 'qpos'"),
        ({"qpos": np.zeros((3, 16)), "joint_names": np.array([f"j{i}" for i in range(16)])}, "not the config's"),
        ({"qpos": np.zeros((3, 4))}, "4 joints"),
        ({"qpos": np.zeros(16)}, r"\(T, N\)"),
        ({"qpos": np.zeros((3, 16)), "keypoints_world": np.zeros((2, 21, 3))}, "keypoints_world must be"),
    ],
)
def test_bad_trajectories_are_refused_by_name(tmp_path, allegro, arrays, message):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(InvalidInput, match=message):
        read_trajectory(path, allegro.joint_names)


def test_view_command_errors(tmp_path, capsys):
    (tmp_path / "text.npz").write_text("not an npz")
    assert main(["view", str(tmp_path / "missing.npz")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["view", str(tmp_path / "text.npz")]) == 2
    assert "not an npz file" in capsys.readouterr().err


def test_view_command_in_chromium(browser, blank_scene, trajectory):
    path, _ = trajectory
    cmd = [sys.executable, "-m", "handretarget.cli.main", "view", str(path), "--port", "0", "--max-seconds", "120"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line, proc.stderr.read()
        started = json.loads(line)
        assert started["frames"] == 30 and started["fps"] == 15
        browser.get(started["url"])
        wait_for(browser, lambda scene: changed_fraction(scene, blank_scene) > 0.01)  # fails if never drawn
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0
