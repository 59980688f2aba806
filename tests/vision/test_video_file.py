"""read_frames: the frames a plain cv2 loop reads, in order, decoded ahead in a thread that has ended once the
generator is closed (early stop, max_frames, an error on either side), and the reader's errors raised."""

from __future__ import annotations

import gc
import threading
import time
from contextlib import closing

import cv2
import numpy as np
import pytest

from handretarget.vision.video_file import open_video, read_frames

N_FRAMES = 12


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """A 64×48 mp4 of ``N_FRAMES`` frames, each one different (a bar moving across a gradient)."""
    path = tmp_path_factory.mktemp("video") / "clip.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (64, 48))
    for i in range(N_FRAMES):
        bgr = np.tile(np.linspace(0, 255, 64, dtype=np.uint8)[None, :, None], (48, 1, 3))
        bgr[:, 4 * i : 4 * i + 4] = (0, 0, 255)
        writer.write(bgr)
    writer.release()
    return path


class FakeCapture:
    """``cap.read()`` giving numbered 4×4 frames, ``frames`` of them (None: without end), raising ``fail`` at
    read ``fail_at``; counts the reads and notes any after ``release``."""

    def __init__(self, frames: int | None = None, fail_at: int | None = None, fail: Exception | None = None):
        self.frames, self.fail_at, self.fail = frames, fail_at, fail
        self.reads, self.released, self.read_after_release = 0, False, False

    def read(self):
        self.read_after_release |= self.released
        if self.fail_at is not None and self.reads == self.fail_at:
            raise self.fail
        if self.frames is not None and self.reads >= self.frames:
            return False, None
        self.reads += 1
        return True, np.full((4, 4, 3), self.reads % 256, np.uint8)

    def release(self):
        self.released = True


def readers() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "read_frames"]


def test_the_same_frames_in_the_same_order_as_a_plain_loop(video, read_video):
    expected = [cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB) for bgr in read_video(video)]
    cap, fps, n = open_video(video)
    try:
        with closing(read_frames(cap, None, ahead=2)) as frames:
            got = list(frames)
    finally:
        cap.release()
    assert (fps, n, len(expected)) == (30.0, N_FRAMES, N_FRAMES)
    assert len(got) == N_FRAMES
    for a, b in zip(got, expected, strict=True):
        assert a.dtype == np.uint8 and a.shape == (48, 64, 3)
        np.testing.assert_array_equal(a, b)
    assert readers() == []


def test_max_frames_reads_no_more_than_asked():
    cap = FakeCapture()
    got = list(read_frames(cap, 5))
    assert [int(f[0, 0, 0]) for f in got] == [1, 2, 3, 4, 5] and cap.reads == 5
    assert readers() == []


def _stopped_reading(cap: FakeCapture) -> bool:
    """No read since the generator closed: none in the next 0.1 s (a reader left running reads on at once)."""
    reads = cap.reads
    time.sleep(0.1)
    return cap.reads == reads


def test_closing_early_ends_the_reader_before_release():
    cap = FakeCapture()
    with closing(read_frames(cap, None, ahead=3)) as frames:
        assert [int(next(frames)[0, 0, 0]) for _ in range(2)] == [1, 2]
        assert len(readers()) == 1
    assert readers() == [] and _stopped_reading(cap)
    assert cap.reads <= 2 + 3 + 1  # the two taken, a full queue, and one waiting to be put
    cap.release()
    assert not cap.read_after_release


def test_an_error_in_the_consumer_loop_ends_the_reader():
    cap = FakeCapture()
    with pytest.raises(KeyError), closing(read_frames(cap, None)) as frames:
        for _ in frames:
            raise KeyError("the consumer failed")
    assert readers() == [] and _stopped_reading(cap)


def test_a_dropped_generator_ends_the_reader():
    cap = FakeCapture()
    frames = read_frames(cap, None)
    next(frames)
    del frames
    gc.collect()
    assert readers() == [] and _stopped_reading(cap)


def test_a_reader_error_is_raised_in_the_consumer():
    cap = FakeCapture(fail_at=3, fail=RuntimeError("the disk went away"))
    got = []
    with pytest.raises(RuntimeError, match="the disk went away"), closing(read_frames(cap, None)) as frames:
        got.extend(int(f[0, 0, 0]) for f in frames)
    assert got == [1, 2, 3] and readers() == []


def test_a_generator_never_iterated_starts_no_reader():
    cap = FakeCapture()
    frames = read_frames(cap, None)
    assert readers() == [] and cap.reads == 0
    frames.close()
