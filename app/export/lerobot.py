"""A recording as a LeRobot dataset, format v3.0 (``codebase_version`` "v3.0"), written with pyarrow and PyAV:

    meta/info.json                       fps, features (dtype, shape, names), path templates, totals
    meta/stats.json                      per feature min/max/mean/std/count (images per channel, in [0, 1])
    meta/tasks.parquet                   task_index, task (the task text is the pandas index, as LeRobot reads it)
    meta/episodes/chunk-000/file-000.parquet   one row per episode: length, tasks, data and video offsets, stats
    meta/handretarget.json               the recording, robot, config hash, and each episode's recording seqs
    data/chunk-000/file-000.parquet      one row per frame, every episode in order
    videos/observation.images.<camera>/chunk-000/file-000.mp4   every episode's frames, concatenated

``action`` is the command answered, ``observation.state`` the previous frame's command (``episodes``), both
float32 as LeRobot's policies take them; ``observation.human.<kind>`` is the human input flattened (NaN where a
frame had another kind); ``server_timestamp`` (float64) is when the server solved the frame. ``timestamp`` is
``frame_index / fps``: LeRobot finds a frame's image in the video by it.

Everything goes to one data file and one video per camera (chunk 0, file 0) whatever its size; LeRobot reads
files over ``data_files_size_in_mb`` all the same.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.export.episodes import (
    ExportEpisode,
    decoded_images,
    has_video,
    human_column,
    human_names,
    human_shapes,
)
from handretarget.export.provenance import PROVENANCE_NAME, provenance
from handretarget.export.stats import ImageStats, vector_stats
from handretarget.export.video import PIX_FMT, VideoWriter
from handretarget.extras import missing_extra
from handretarget.record import RecordingInfo, RecordingReader

try:
    import pyarrow as pa
    import pyarrow.parquet as pq
except ImportError as exc:
    raise missing_extra("export", exc) from exc

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000  # LeRobot's defaults: files per chunk, and the size a file grows to before the next
DATA_FILES_SIZE_IN_MB = 100
VIDEO_FILES_SIZE_IN_MB = 200
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE + ".parquet"
FIRST = {"chunk_index": 0, "file_index": 0}


def _scalar(dtype: str) -> dict:
    return {"dtype": dtype, "shape": [1], "names": None}


def _vector(names: list[str]) -> dict:
    return {"dtype": "float32", "shape": [len(names)], "names": names}


def write_lerobot(rec: RecordingReader, info: RecordingInfo, episodes: list[ExportEpisode], fps: int, out: Path,
                  camera: str = "camera") -> dict:  # fmt: skip
    """Write the dataset into the empty directory ``out``; its info.json."""
    shapes = human_shapes(episodes)
    human_keys = {kind: f"observation.human.{kind}" for kind in shapes}
    video_key = f"observation.images.{camera}" if has_video(rec, episodes) else None
    tasks = list(dict.fromkeys(ep.task for ep in episodes))
    task_index = {task: i for i, task in enumerate(tasks)}

    lengths = [ep.length for ep in episodes]
    starts = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    columns: dict[str, np.ndarray] = {
        "observation.state": np.concatenate([ep.state for ep in episodes]).astype(np.float32),
        "action": np.concatenate([ep.action for ep in episodes]).astype(np.float32),
        **{key: np.concatenate([human_column(ep, kind, shapes[kind]).reshape(ep.length, -1) for ep in episodes])
           .astype(np.float32) for kind, key in human_keys.items()},
        "server_timestamp": np.concatenate([ep.timestamp for ep in episodes]),
        "timestamp": np.concatenate([np.arange(n) / fps for n in lengths]).astype(np.float32),
        "frame_index": np.concatenate([np.arange(n) for n in lengths]).astype(np.int64),
        "episode_index": np.repeat(np.arange(len(episodes)), lengths).astype(np.int64),
        "index": np.arange(starts[-1], dtype=np.int64),
        "task_index": np.repeat([task_index[ep.task] for ep in episodes], lengths).astype(np.int64),
    }  # fmt: skip

    features = {
        "observation.state": _vector(list(info.joint_names)),
        "action": _vector(list(info.joint_names)),
        **{key: _vector(human_names(kind, shapes[kind])) for kind, key in human_keys.items()},
        "server_timestamp": _scalar("float64"),
        "timestamp": _scalar("float32"),
        **{k: _scalar("int64") for k in ("frame_index", "episode_index", "index", "task_index")},
    }

    image_stats: list[ImageStats] = []
    if video_key is not None:
        path = out / VIDEO_PATH.format(video_key=video_key, **FIRST)
        path.parent.mkdir(parents=True)
        video = VideoWriter(path, fps)
        try:
            for i, ep in enumerate(episodes):
                image_stats.append(ImageStats())
                for rgb in decoded_images(rec, ep):
                    video.write(rgb)
                    image_stats[-1].add(rgb[: video.shape[0], : video.shape[1]])
                if video.frames != starts[i + 1]:  # the video would drift from the data
                    raise InvalidInput(f"video: episode {ep.index} gave {video.frames - starts[i]} images for "
                                       f"{ep.length} frames")  # fmt: skip
        finally:
            video.close()
        h, w, c = video.shape
        features[video_key] = {
            "dtype": "video", "shape": [h, w, c], "names": ["height", "width", "channels"],
            "info": {"video.height": h, "video.width": w, "video.codec": video.codec, "video.pix_fmt": PIX_FMT,
                     "video.is_depth_map": False, "video.fps": fps, "video.channels": c, "has_audio": False},
        }  # fmt: skip

    _write_data(out, columns, features)
    _write_tasks(out, tasks)
    _write_episodes(out, episodes, columns, starts, task_index, video_key, image_stats, fps)
    stats = {key: vector_stats(values) for key, values in columns.items()}
    if video_key is not None:
        total = ImageStats()
        for s in image_stats:
            total.merge(s)
        stats[video_key] = total.to_json()
    _write_json(out / "meta" / "stats.json", stats)

    dataset_info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": info.robot,
        "total_episodes": len(episodes),
        "total_frames": int(starts[-1]),
        "total_tasks": len(tasks),
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILES_SIZE_IN_MB,
        "video_files_size_in_mb": VIDEO_FILES_SIZE_IN_MB,
        "fps": fps,
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH if video_key is not None else None,
        "features": features,
    }
    _write_json(out / "meta" / "info.json", dataset_info)
    _write_json(out / "meta" / PROVENANCE_NAME, provenance(info, episodes, fps, "lerobot"))
    return dataset_info


def _write_json(path: Path, body: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(body, indent=4, ensure_ascii=False, allow_nan=False) + "\n")


def _arrow_column(values: np.ndarray, dtype: str) -> pa.Array:
    if values.ndim == 1:
        return pa.array(values)
    flat = pa.array(values.reshape(-1), type=pa.from_numpy_dtype(np.dtype(dtype)))
    return pa.FixedSizeListArray.from_arrays(flat, values.shape[1])


def _write_data(out: Path, columns: dict[str, np.ndarray], features: dict) -> None:
    table = pa.table({key: _arrow_column(values, features[key]["dtype"]) for key, values in columns.items()})
    path = out / DATA_PATH.format(**FIRST)
    path.parent.mkdir(parents=True)
    pq.write_table(table, path)


def _write_tasks(out: Path, tasks: list[str]) -> None:
    """task_index and task; the pandas metadata makes ``task`` the index, as ``pd.read_parquet`` gives LeRobot."""
    table = pa.table({"task_index": pa.array(range(len(tasks)), type=pa.int64()), "task": pa.array(tasks)})
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64",
             "metadata": None},
            {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": None},
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }  # fmt: skip
    table = table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})
    (out / "meta").mkdir(exist_ok=True)
    pq.write_table(table, out / "meta" / "tasks.parquet")


def _write_episodes(out: Path, episodes: list[ExportEpisode], columns: dict[str, np.ndarray], starts: np.ndarray,
                    task_index: dict[str, int], video_key: str | None, image_stats: list[ImageStats],
                    fps: int) -> None:  # fmt: skip
    rows = []
    for i, ep in enumerate(episodes):
        lo, hi = int(starts[i]), int(starts[i + 1])
        row = {"episode_index": i, "tasks": [ep.task], "length": ep.length, "data/chunk_index": 0,
               "data/file_index": 0, "dataset_from_index": lo, "dataset_to_index": hi}  # fmt: skip
        if video_key is not None:
            row |= {
                f"videos/{video_key}/chunk_index": 0,
                f"videos/{video_key}/file_index": 0,
                f"videos/{video_key}/from_timestamp": lo / fps,
                f"videos/{video_key}/to_timestamp": hi / fps,
            }
        for key, values in columns.items():
            for stat, value in vector_stats(values[lo:hi]).items():
                row[f"stats/{key}/{stat}"] = value
        if video_key is not None:
            for stat, value in image_stats[i].to_json().items():
                row[f"stats/{video_key}/{stat}"] = value
        row |= {"meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0}
        rows.append(row)
    path = out / EPISODES_PATH.format(**FIRST)
    path.parent.mkdir(parents=True)
    pq.write_table(pa.Table.from_pylist(rows), path)
