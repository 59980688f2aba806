"""The two executors behind one interface: a worker that dies, Ray absent, and Ray giving the pool's outputs."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from handretarget.dataset.executors import PoolExecutor, RayExecutor
from handretarget.dataset.run import run_dataset
from handretarget.dataset.tasks import VideoTask, make_tasks
from handretarget.dataset.worker import result
from handretarget.errors import MissingExtra


def die_on_dead(task: VideoTask) -> dict:
    """A stand-in worker: the process dies on a task named ``dead``, as one killed mid-write would."""
    if task.name == "dead":
        os._exit(1)
    return result(task, "done", frames=1)


def _task(name: str, tmp_path) -> VideoTask:
    return VideoTask(video=str(tmp_path / f"{name}.mp4"), name=name, output=str(tmp_path / f"{name}.npz"),
                     fmt="npz", config="allegro_right")  # fmt: skip


def test_a_dead_worker_fails_its_video_and_the_pool_goes_on(tmp_path):
    with PoolExecutor(1, fn=die_on_dead) as pool:
        (dead,) = list(pool.run([_task("dead", tmp_path)]))
        assert dead["status"] == "failed" and "worker process died" in dead["error"] and dead["name"] == "dead"
        later = list(pool.run([_task("a", tmp_path), _task("b", tmp_path)]))  # a fresh pool
    assert sorted((r["name"], r["status"], r["frames"]) for r in later) == [("a", "done", 1), ("b", "done", 1)]
    assert not (tmp_path / "dead.npz").exists()


def test_ray_missing_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray → ImportError
    with pytest.raises(MissingExtra, match=r"ray is not installed.*handretarget\[ray\]"):
        RayExecutor("auto")


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False)
    yield ray
    ray.shutdown()


def test_ray_writes_what_the_pool_writes(ray_cluster, clips, reference, tmp_path):
    tasks = make_tasks(clips[0].parent, tmp_path, "npz", "allegro_right")
    executor = RayExecutor("auto")
    assert executor.workers == 2
    run = run_dataset(tasks, tmp_path, lambda: executor, progress=False)
    assert ray_cluster.is_initialized()  # a cluster it did not start is left running
    assert [v["status"] for v in run.videos] == ["done"] * len(clips)
    for task, clip in zip(tasks, clips, strict=True):
        with np.load(task.output, allow_pickle=False) as data:
            for key in ("qpos", "keypoints_world", "keypoints_image", "detected", "retargeted"):
                np.testing.assert_array_equal(data[key], reference[clip.name][key], err_msg=key)
    assert all(v["pid"] != os.getpid() for v in run.videos)  # ran in Ray's workers, not here
