"""``handretarget dataset``: LeRobot episodes read back, a failing video reported with exit 2, bad inputs."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from tests.dataset.clips import make_clips, run_cli


@pytest.fixture(scope="module")
def videos(tmp_path_factory) -> Path:
    return make_clips(tmp_path_factory.mktemp("videos"), 2, frames=12)[0].parent


@pytest.fixture(scope="module")
def lerobot(videos, tmp_path_factory) -> tuple[Path, dict, str]:
    out = tmp_path_factory.mktemp("lerobot")
    code, stdout, err = run_cli("dataset", videos, "-o", out, "--format", "lerobot", "--workers", "2")
    assert code == 0, err
    return out, json.loads(stdout), err


def test_lerobot_has_one_episode_per_video_with_its_frames(lerobot, videos):
    out, summary, err = lerobot
    assert (summary["videos"], summary["done"], summary["failed"]) == (2, 2, 0)
    dataset = out / "lerobot"
    info = json.loads((dataset / "meta" / "info.json").read_text())
    retargeted = [v["retargeted"] for v in summary["videos_detail"]]
    assert min(retargeted) >= 10  # the hand is in nearly every frame of each clip
    assert (info["total_episodes"], info["total_frames"], info["fps"]) == (2, sum(retargeted), 30)
    data = pq.read_table(dataset / "data" / "chunk-000" / "file-000.parquet")
    episode, frame = data.column("episode_index").to_numpy(), data.column("frame_index").to_numpy()
    assert np.bincount(episode).tolist() == retargeted
    assert [int(frame[episode == i].max()) for i in range(2)] == [n - 1 for n in retargeted]
    episodes = pq.read_table(dataset / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    assert [e["length"] for e in episodes] == retargeted and [e["tasks"] for e in episodes] == [["clip0.mp4"],
                                                                                                ["clip1.mp4"]]
    provenance = json.loads((dataset / "meta" / "handretarget.json").read_text())
    assert provenance["recording"] is None
    assert [e["recording"] for e in provenance["episodes"]] == summary["dataset"]["recordings"]
    assert "LeRobot dataset of 2 episode(s)" in err


def test_a_rerun_skips_every_video_and_keeps_the_dataset(lerobot, videos):
    out, _, _ = lerobot
    info = out / "lerobot" / "meta" / "info.json"
    before = info.stat().st_mtime_ns
    code, stdout, err = run_cli("dataset", videos, "-o", out, "--format", "lerobot", "--no-progress")
    summary = json.loads(stdout)
    assert code == 0 and (summary["skipped"], summary["done"], summary["dataset"]) == (2, 0, None)
    assert "2 video(s) already done" in err and info.stat().st_mtime_ns == before


def test_a_failing_video_exits_2_listed_while_the_other_is_written(videos, tmp_path):
    mixed = tmp_path / "videos"
    mixed.mkdir()
    shutil.copy(videos / "clip0.mp4", mixed / "good.mp4")
    (mixed / "junk.avi").write_bytes(b"\x00" * 100)
    out = tmp_path / "out"
    code, stdout, err = run_cli("dataset", mixed, "-o", out, "--workers", "1", "--retries", "1", "--no-progress")
    summary = json.loads(stdout)
    assert code == 2 and (summary["done"], summary["failed"]) == (1, 1)
    (failure,) = summary["failures"]
    assert failure["video"] == str(mixed / "junk.avi") and failure["attempts"] == 2
    assert "failed after 2 attempt(s)" in err and "junk.avi" in err
    assert [p.name[:5] for p in out.iterdir()] == ["good-"] and next(out.iterdir()).suffix == ".npz"
    with np.load(next(out.iterdir())) as data:
        assert len(data["detected"]) == 12


@pytest.mark.parametrize("case", ["missing", "empty", "list_missing"])
def test_bad_inputs_exit_2_with_the_reason(tmp_path, case):
    source = tmp_path / "in"
    if case == "empty":
        source.mkdir()
    elif case == "list_missing":
        source = tmp_path / "list.txt"
        source.write_text("nowhere.mp4\n")
    code, stdout, err = run_cli("dataset", source, "-o", tmp_path / "out")
    reason = {"missing": "no such directory", "empty": "no videos in it", "list_missing": "not found"}[case]
    assert code == 2 and stdout == "" and reason in err
    assert not (tmp_path / "out").exists()  # refused before anything was made


def test_ray_not_importable_exits_2(videos, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    code, _, err = run_cli("dataset", videos, "-o", tmp_path / "out", "--ray", "auto")
    assert code == 2 and "it comes with the 'ray' extra" in err
