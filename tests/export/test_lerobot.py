"""``handretarget export --format lerobot``: the v3.0 layout read back with pyarrow and PyAV, every frame
against the recording."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from handretarget.export.video import read_video
from handretarget.record import RecordingStore
from tests.export.recording import JOINTS, LENGTHS, NO_COMMAND, TASKS, commanded, decode, make_recording, run_cli

VIDEO = "observation.images.camera"
FPS = 10


@pytest.fixture(scope="module")
def dataset(recorded, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "lerobot"
    code, stdout, err = run_cli("export", recorded.directory, "--format", "lerobot", "-o", out)
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["episodes"] == [0, 1] and summary["frames"] == sum(LENGTHS) - 2 and summary["fps"] == FPS
    return out


def _column(table, key: str) -> np.ndarray:
    """The column as numpy in its stored dtype: (rows, size) for a fixed-size list."""
    column = table.column(key).combine_chunks()
    if pa.types.is_fixed_size_list(column.type):
        return column.flatten().to_numpy().reshape(len(column), column.type.list_size)
    return column.to_numpy()


def test_the_layout_is_lerobot_v3(dataset):
    files = sorted(str(p.relative_to(dataset)) for p in dataset.rglob("*") if p.is_file())
    assert files == [
        "data/chunk-000/file-000.parquet", "meta/episodes/chunk-000/file-000.parquet", "meta/handretarget.json",
        "meta/info.json", "meta/stats.json", "meta/tasks.parquet",
        f"videos/{VIDEO}/chunk-000/file-000.mp4",
    ]  # fmt: skip
    info = json.loads((dataset / "meta/info.json").read_text())
    n = sum(LENGTHS) - 2
    assert (info["codebase_version"], info["fps"], info["robot_type"]) == ("v3.0", FPS, "allegro_right")
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (2, n, 2)
    assert info["splits"] == {"train": "0:2"} and info["chunks_size"] == 1000
    chunk = {"chunk_index": 0, "file_index": 0}
    assert info["data_path"].format(**chunk) == "data/chunk-000/file-000.parquet"
    assert info["video_path"].format(video_key=VIDEO, **chunk) == f"videos/{VIDEO}/chunk-000/file-000.mp4"
    f = info["features"]
    for key in ("observation.state", "action"):
        assert f[key] == {"dtype": "float32", "shape": [16], "names": JOINTS}
    assert f["observation.human.keypoints"]["shape"] == [63]
    assert f["observation.human.keypoints"]["names"][-3:] == ["little_tip.x", "little_tip.y", "little_tip.z"]
    assert f[VIDEO]["dtype"] == "video" and f[VIDEO]["shape"] == [48, 64, 3]
    assert f[VIDEO]["info"]["video.codec"] in ("h264", "mpeg4") and f[VIDEO]["info"]["video.pix_fmt"] == "yuv420p"
    assert f[VIDEO]["info"]["video.fps"] == FPS
    data = pq.read_table(dataset / "data/chunk-000/file-000.parquet")
    assert set(data.column_names) == set(f) - {VIDEO} and data.num_rows == n
    for key, feature in f.items():
        if key != VIDEO:
            assert _column(data, key).shape[1:] == (() if feature["shape"] == [1] else tuple(feature["shape"])), key


def test_every_frame_is_the_recordings(dataset, recorded):
    data = pq.read_table(dataset / "data/chunk-000/file-000.parquet")
    action, state = _column(data, "action"), _column(data, "observation.state")
    human = _column(data, "observation.human.keypoints")
    assert action.dtype == np.float32
    row = 0
    for episode, frames in recorded.frames.items():
        kept = commanded(frames)
        assert len(kept) == len(frames) - 1 and frames[NO_COMMAND].qpos is None
        for i, frame in enumerate(kept):
            assert action[row].tobytes() == frame.qpos.astype(np.float32).tobytes()
            previous = kept[max(i - 1, 0)].qpos
            assert state[row].tobytes() == previous.astype(np.float32).tobytes()
            assert human[row].tobytes() == frame.human.values.reshape(-1).astype(np.float32).tobytes()
            assert data.column("server_timestamp")[row].as_py() == frame.timestamp
            assert data.column("timestamp")[row].as_py() == pytest.approx(i / FPS, abs=1e-6)
            assert data.column("frame_index")[row].as_py() == i
            assert data.column("episode_index")[row].as_py() == episode
            assert data.column("index")[row].as_py() == row
            assert data.column("task_index")[row].as_py() == episode  # one task per episode, in order
            row += 1
    assert row == data.num_rows


def test_episodes_and_tasks_say_where_each_episode_is(dataset):
    episodes = pq.read_table(dataset / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    tasks = pq.read_table(dataset / "meta/tasks.parquet")
    assert tasks.to_pylist() == [{"task_index": i, "task": t} for i, t in enumerate(TASKS)]
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]
    start = 0
    for i, (ep, n) in enumerate(zip(episodes, LENGTHS, strict=True)):
        n -= 1  # the frame without a command
        assert (ep["episode_index"], ep["tasks"], ep["length"]) == (i, [TASKS[i]], n)
        assert (ep["dataset_from_index"], ep["dataset_to_index"]) == (start, start + n)
        assert (ep["data/chunk_index"], ep["data/file_index"], ep["meta/episodes/file_index"]) == (0, 0, 0)
        assert ep[f"videos/{VIDEO}/from_timestamp"] == pytest.approx(start / FPS)
        assert ep[f"videos/{VIDEO}/to_timestamp"] == pytest.approx((start + n) / FPS)
        assert ep["stats/action/count"] == [n] and ep[f"stats/{VIDEO}/count"] == [n]
        start += n


def test_the_video_holds_every_frame_close_to_its_jpeg(dataset, recorded):
    video, times = read_video(dataset / f"videos/{VIDEO}/chunk-000/file-000.mp4")
    jpegs = [decode(f.image) for frames in recorded.frames.values() for f in commanded(frames)]
    assert video.shape == (len(jpegs), 48, 64, 3)
    np.testing.assert_allclose(times, np.arange(len(jpegs)) / FPS, atol=1e-6)
    errors = [np.abs(v.astype(int) - j.astype(int)).mean() for v, j in zip(video, jpegs, strict=True)]
    assert max(errors) < 4.0  # lossy: within a few levels of 255 on average
    # and each frame is nearest its own JPEG, not its neighbour's (the square moves 3 px a frame)
    for k, v in enumerate(video):
        distances = [np.abs(v.astype(int) - j.astype(int)).mean() for j in jpegs]
        assert int(np.argmin(distances)) == k


def test_stats_are_those_of_the_data(dataset):
    stats = json.loads((dataset / "meta/stats.json").read_text())
    data = pq.read_table(dataset / "data/chunk-000/file-000.parquet")
    for key in ("action", "observation.state", "observation.human.keypoints", "timestamp", "index"):
        x = _column(data, key).astype(np.float64).reshape(data.num_rows, -1)
        s = stats[key]
        np.testing.assert_allclose(s["min"], x.min(0))
        np.testing.assert_allclose(s["max"], x.max(0))
        np.testing.assert_allclose(s["mean"], x.mean(0))
        np.testing.assert_allclose(s["std"], x.std(0))
        assert s["count"] == [data.num_rows]
    image = stats[VIDEO]
    assert np.array(image["mean"]).shape == (3, 1, 1) and image["count"] == [data.num_rows]
    assert 0.0 <= np.min(image["min"]) < np.max(image["max"]) <= 1.0


def test_a_recording_without_images_has_no_video(tmp_path):
    rec = make_recording(RecordingStore(tmp_path / "recordings"), images=False)
    code, _, err = run_cli("export", "--store", rec.store.root, "--id", rec.id, "--format", "lerobot",
                           "-o", tmp_path / "out")  # fmt: skip
    assert code == 0, err
    info = json.loads((tmp_path / "out/meta/info.json").read_text())
    assert info["video_path"] is None and VIDEO not in info["features"] and not (tmp_path / "out/videos").exists()
    assert info["total_frames"] == sum(LENGTHS) - 2
