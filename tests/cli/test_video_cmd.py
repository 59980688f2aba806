"""``handretarget video``: one row per frame, hand or not; the streaming path; the last command held."""

from __future__ import annotations

import contextlib
import io
import logging
from pathlib import Path

import cv2
import numpy as np
import pytest

from handretarget.cli.main import main

VIDEO = Path(__file__).resolve().parents[2] / ".." / "shared" / "fixtures" / "human_hand_video.mp4"
N_FRAMES = 40
DETECTION_KEYS = {
    "detected", "keypoints_world", "keypoints_image", "handedness", "score", "detect_ms", "fps", "image_size",
}
RETARGET_KEYS = {"qpos", "retargeted", "converged", "cost", "iterations", "retarget_ms", "joint_names"}


def _video(*args) -> tuple[int, str]:
    """Run ``handretarget video`` in-process; (exit code, stderr)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["video", *map(str, args)])
    return code, err.getvalue()


def _write_video(path: Path, frames_rgb: list[np.ndarray], fps: float = 30.0) -> Path:
    height, width = frames_rgb[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
    for rgb in frames_rgb:
        writer.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


def _video_frames(n: int) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(VIDEO))
    frames = [cv2.cvtColor(cap.read()[1], cv2.COLOR_BGR2RGB) for _ in range(n)]
    cap.release()
    return frames


@pytest.fixture(scope="module")
def shared_video() -> Path:
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    return VIDEO


@pytest.fixture(scope="module")
def full_run(shared_video, tmp_path_factory) -> tuple[dict[str, np.ndarray], str]:
    out = tmp_path_factory.mktemp("video") / "out.npz"
    code, err = _video(shared_video, "-o", out, "--max-frames", N_FRAMES)
    assert code == 0, err
    with np.load(out, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}, err


def test_one_row_per_frame_with_the_documented_arrays(full_run, right_retargeter):
    data, err = full_run
    assert set(data) == DETECTION_KEYS | RETARGET_KEYS
    T, N = N_FRAMES, len(right_retargeter.joint_names)
    assert data["detected"].shape == data["retargeted"].shape == (T,) and data["detected"].dtype == bool
    assert data["keypoints_world"].shape == data["keypoints_image"].shape == (T, 21, 3)
    assert data["handedness"].shape == data["score"].shape == data["detect_ms"].shape == (T,)
    assert data["qpos"].shape == (T, N) and list(data["joint_names"]) == right_retargeter.joint_names
    assert data["fps"] == 30.0 and tuple(data["image_size"]) == (1280, 720)
    assert data["detected"].mean() >= 0.95
    assert set(data["handedness"][data["detected"]]) == {"right"}
    np.testing.assert_array_equal(data["retargeted"], data["detected"])  # a right hand on allegro_right
    assert (data["detect_ms"] > 0).all()
    assert np.isfinite(data["retarget_ms"][data["retargeted"]]).all()
    assert np.isnan(data["retarget_ms"][~data["retargeted"]]).all()
    assert f"{N_FRAMES} frames" in err and "with a hand" in err and "detect p50" in err and "retarget p50" in err


def test_qpos_is_the_streaming_path_within_limits(full_run, right_retargeter):
    data, _ = full_run
    q = data["qpos"]
    assert np.isfinite(q).all()  # the hand is seen in frame 0, so nothing is NaN
    assert (q >= right_retargeter.lower - 1e-9).all() and (q <= right_retargeter.upper + 1e-9).all()
    session = right_retargeter.new_session()
    rows = np.flatnonzero(data["retargeted"])
    expected = np.stack([session.retarget(data["keypoints_world"][t], frame="world").qpos for t in rows])
    np.testing.assert_allclose(q[rows], expected, atol=1e-12)
    assert data["converged"][rows].mean() >= 0.95


def test_keypoints_only_detects_the_same_and_omits_qpos(shared_video, full_run, tmp_path):
    out = tmp_path / "kp.npz"
    code, err = _video(shared_video, "-o", out, "--max-frames", N_FRAMES, "--keypoints-only")
    assert code == 0, err
    data = np.load(out)
    assert set(data.files) == DETECTION_KEYS
    assert "retargeted" not in err and "retarget p50" not in err
    np.testing.assert_array_equal(data["detected"], full_run[0]["detected"])
    np.testing.assert_allclose(data["keypoints_world"], full_run[0]["keypoints_world"], equal_nan=True, atol=1e-9)


def test_frames_without_a_hand_keep_their_row(tmp_path):
    path = _write_video(tmp_path / "grey.mp4", [np.full((120, 160, 3), 128, dtype=np.uint8)] * 10)
    out = tmp_path / "out.npz"
    code, err = _video(path, "-o", out)
    assert code == 0, err
    data = np.load(out)
    assert data["detected"].shape == (10,) and not data["detected"].any() and not data["retargeted"].any()
    assert np.isnan(data["keypoints_world"]).all() and np.isnan(data["keypoints_image"]).all()
    assert list(data["handedness"]) == [""] * 10 and np.isnan(data["score"]).all()
    assert data["qpos"].shape == (10, 16) and np.isnan(data["qpos"]).all()  # nothing to hold before a hand
    assert not data["converged"].any() and np.isnan(data["cost"]).all()
    assert "10 frames" in err and "0 retargeted" in err and "retarget p50 n/a" in err


def test_a_lost_hand_holds_the_last_command(shared_video, tmp_path):
    hand = _video_frames(8)
    grey = [np.full_like(hand[0], 128)] * 4
    path = _write_video(tmp_path / "gap.mp4", hand[:4] + grey + hand[4:])
    out = tmp_path / "out.npz"
    assert _video(path, "-o", out)[0] == 0
    data = np.load(out)
    seen = np.array([True] * 4 + [False] * 4 + [True] * 4)
    np.testing.assert_array_equal(data["detected"], seen)
    np.testing.assert_array_equal(data["retargeted"], seen)
    q = data["qpos"]
    np.testing.assert_array_equal(q[4:8], np.repeat(q[3:4], 4, axis=0))
    assert np.abs(q[8] - q[3]).max() > 0  # retargeted again once the hand is back


def test_a_hand_of_the_other_side_is_detected_not_retargeted(shared_video, tmp_path, caplog):
    out = tmp_path / "out.npz"
    with caplog.at_level(logging.WARNING, logger="handretarget.cli.video_cmd"):
        code, _ = _video(shared_video, "-o", out, "--max-frames", 10, "--config", "allegro_left")
    assert code == 0
    data = np.load(out)
    assert data["detected"].all() and not data["retargeted"].any() and np.isnan(data["qpos"]).all()
    warnings = [rec for rec in caplog.records if "not retargeted" in rec.getMessage()]
    assert len(warnings) == 1 and "a right hand" in warnings[0].getMessage()  # once, not per frame


@pytest.mark.parametrize("case", ["missing", "garbage"])
def test_unreadable_video_exits_2(tmp_path, case):
    path = tmp_path / "in.mp4"
    if case == "garbage":
        path.write_bytes(b"not a video at all")
    code, err = _video(path, "-o", tmp_path / "out.npz")
    assert code == 2
    message = "no such file" if case == "missing" else "not a readable video"
    assert err.startswith("handretarget: error: ") and f"{path}: {message}" in err
    assert not (tmp_path / "out.npz").exists()


def test_render_writes_the_frame_beside_the_robot(shared_video, tmp_path, read_video):
    side = tmp_path / "side.mp4"
    code, _ = _video(str(shared_video), "-o", str(tmp_path / "v.npz"), "--max-frames", "8", "--render", str(side))
    assert code == 0
    frames = read_video(side)
    assert len(frames) == 8
    height, width = frames[0].shape[:2]
    assert height == 480 and width == 854 + 480  # 1280×720 scaled to 480 high: 853.3, made even for the codec
    robot_half = frames[4][:, -480:].astype(int)
    assert (robot_half.sum(-1) < 300).mean() > 0.05  # the dark robot hand is drawn, not a blank panel


def test_render_needs_the_trajectory(shared_video, tmp_path):
    code, err = _video(str(shared_video), "-o", str(tmp_path / "v.npz"), "--keypoints-only", "--render", "x.mp4")
    assert code == 2 and "--render needs the joint trajectory" in err
