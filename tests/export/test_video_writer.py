"""The mp4 writer alone: one size per video, odd sides cropped, and a frame too small to encode refused
without leaving the writer unusable."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.export.video import VideoWriter, read_video


def _frame(height: int, width: int, value: int) -> np.ndarray:
    return np.full((height, width, 3), value, dtype=np.uint8)


def test_frames_come_back_in_order_cropped_to_even_sides(tmp_path):
    video = VideoWriter(tmp_path / "v.mp4", fps=10)
    for value in (40, 200, 120):
        video.write(_frame(33, 48, value))
    video.close()
    assert video.shape == (32, 48, 3)
    frames, times = read_video(tmp_path / "v.mp4")
    assert frames.shape == (3, 32, 48, 3)
    np.testing.assert_allclose(frames.reshape(3, -1).mean(1), [40, 200, 120], atol=6)
    np.testing.assert_allclose(times, [0.0, 0.1, 0.2])


def test_a_frame_of_another_size_is_refused(tmp_path):
    video = VideoWriter(tmp_path / "v.mp4", fps=10)
    video.write(_frame(32, 48, 100))
    with pytest.raises(InvalidInput, match="48x32"):
        video.write(_frame(32, 64, 100))
    video.close()
    assert video.frames == 1


def test_a_frame_too_small_leaves_the_video_to_the_next_frame(tmp_path):
    video = VideoWriter(tmp_path / "v.mp4", fps=10)
    with pytest.raises(InvalidInput, match="too small"):
        video.write(_frame(1, 48, 100))
    video.write(_frame(32, 48, 100))
    video.close()
    frames, _ = read_video(tmp_path / "v.mp4")
    assert frames.shape == (1, 32, 48, 3)
    assert video.shape == (32, 48, 3)


def test_shape_before_any_frame_says_so(tmp_path):
    video = VideoWriter(tmp_path / "v.mp4", fps=10)
    with pytest.raises(RuntimeError, match="no frame"):
        _ = video.shape
    video.close()
