"""A run on the process pool: the same arrays as ``handretarget video``, resumed by output, failures retried."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from handretarget.dataset.executors import Executor, PoolExecutor
from handretarget.dataset.run import run_dataset
from handretarget.dataset.tasks import make_tasks
from handretarget.dataset.worker import process_video

COMPARED = ("qpos", "keypoints_world", "keypoints_image", "detected", "retargeted", "handedness", "joint_names")


class InProcess(Executor):
    """Runs every task here, one after another, and keeps the names it ran (what a resumed run did)."""

    workers = 1

    def __init__(self):
        self.ran: list[str] = []

    def run(self, tasks):
        for task in tasks:
            self.ran.append(task.name)
            yield process_video(task)


@pytest.fixture(scope="module")
def pooled(clips, tmp_path_factory):
    """The clips' folder processed by 2 pool workers: (tasks, run, OUT)."""
    out = tmp_path_factory.mktemp("pooled")
    tasks = make_tasks(clips[0].parent, out, "npz", "allegro_right")
    run = run_dataset(tasks, out, lambda: PoolExecutor(2), progress=False)
    return tasks, run, out


def test_two_pool_workers_write_what_the_video_command_writes(pooled, clips, reference):
    tasks, run, _ = pooled
    assert [v["status"] for v in run.videos] == ["done"] * len(clips)
    assert len({v["pid"] for v in run.videos}) == 2  # both workers took a video
    for task, clip in zip(tasks, clips, strict=True):
        assert Path(task.video) == clip
        with np.load(task.output, allow_pickle=False) as data:
            got = {k: data[k] for k in data.files}
        want = reference[clip.name]
        assert set(got) == set(want)
        for key in COMPARED:
            np.testing.assert_array_equal(got[key], want[key], err_msg=key)
        assert got["detected"].mean() > 0.9 and np.isfinite(got["qpos"][got["retargeted"]]).all()
    assert [v["frames"] for v in run.videos] == [len(reference[c.name]["detected"]) for c in clips]


def test_a_rerun_does_no_work_for_done_videos(pooled):
    tasks, _, out = pooled
    before = {t.name: Path(t.output).stat().st_mtime_ns for t in tasks}

    def no_executor():
        raise AssertionError("an executor was made although every video is done")

    again = run_dataset(tasks, out, no_executor, progress=False)
    assert [v["status"] for v in again.videos] == ["skipped"] * len(tasks)
    assert [v["attempts"] for v in again.videos] == [0] * len(tasks)
    assert [v["frames"] for v in again.videos] == [v["frames"] for v in pooled[1].videos]
    assert {t.name: Path(t.output).stat().st_mtime_ns for t in tasks} == before


def test_only_the_missing_output_is_made_again_and_a_partial_one_is_not_done(pooled, tmp_path):
    tasks, _, out = pooled
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    tasks = make_tasks(Path(tasks[0].video).parent, copy, "npz", "allegro_right")
    Path(tasks[1].output).unlink()
    partial = copy / f".{Path(tasks[1].output).name}.partial-deadbeef"  # what a killed worker leaves
    partial.write_bytes(b"half an npz")
    executor = InProcess()
    run = run_dataset(tasks, copy, lambda: executor, progress=False)
    assert executor.ran == [tasks[1].name]
    assert [v["status"] for v in run.videos] == ["skipped", "done", "skipped"]
    assert run.removed == [str(partial)] and not partial.exists()
    with np.load(tasks[1].output) as fresh, np.load(Path(out) / Path(tasks[1].output).name) as first:
        np.testing.assert_array_equal(fresh["qpos"], first["qpos"])
    assert not list(copy.glob(".*partial*"))


def test_a_broken_video_is_retried_and_reported_while_the_others_finish(clips, tmp_path):
    videos = tmp_path / "videos"
    videos.mkdir()
    shutil.copy(clips[0], videos / "a.mp4")
    (videos / "b.mp4").write_bytes(b"not a video at all")
    out = tmp_path / "out"
    executor = InProcess()
    tasks = make_tasks(videos, out, "npz", "allegro_right")
    run = run_dataset(tasks, out, lambda: executor, retries=2, progress=False)
    good, bad = run.videos
    assert good["status"] == "done" and good["attempts"] == 1 and Path(good["output"]).is_file()
    assert bad["status"] == "failed" and bad["attempts"] == 3 and "not a readable video" in bad["error"]
    assert executor.ran == [tasks[0].name, tasks[1].name, tasks[1].name, tasks[1].name]
    assert run.failed == [bad] and not Path(bad["output"]).exists()
    assert sorted(p.name for p in out.iterdir()) == [Path(good["output"]).name]  # nothing half-written
