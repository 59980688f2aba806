"""What an export takes from a recording: the frame rate it states, and the episodes it chooses."""

from __future__ import annotations

import numpy as np

from handretarget.export.episodes import DEFAULT_FPS, ExportEpisode, estimate_fps


def _episode(timestamp, t=None) -> ExportEpisode:
    timestamp = np.asarray(timestamp, dtype=np.float64)
    n = len(timestamp)
    t = np.full(n, np.nan) if t is None else np.asarray(t, dtype=np.float64)
    q = np.zeros((n, 2))
    return ExportEpisode(index=0, task="", seq=np.arange(n), timestamp=timestamp, t=t, action=q, state=q)


def test_the_rate_comes_from_the_client_times_when_every_frame_has_one():
    solved_fast = 1000.0 + np.arange(10) * 0.004  # a video solved at 250 Hz, its frames 1/25 s apart
    assert estimate_fps([_episode(solved_fast, np.arange(10) / 25)]) == 25
    assert estimate_fps([_episode(solved_fast)]) == 250  # no client times: the server's clock
    partial = np.arange(10) / 25
    partial[3] = np.nan
    assert estimate_fps([_episode(solved_fast, partial)]) == 250


def test_the_rate_is_the_median_gap_over_every_episode():
    a = _episode(np.cumsum([0, 0.1, 0.1, 0.5, 0.1]))  # one long gap (a frame left out) does not move it
    b = _episode([5.0, 5.1, 5.2])
    assert estimate_fps([a, b]) == 10
    assert estimate_fps([_episode([1.0])]) == DEFAULT_FPS
    assert estimate_fps([_episode([1.0, 1.0, 1.0])]) == DEFAULT_FPS  # no positive gap to measure
