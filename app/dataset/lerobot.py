"""``--format lerobot``: every finished video's recording (``OUT/recordings/<name>/``) exported as one LeRobot
v3.0 dataset, ``OUT/lerobot/``, one episode per video in the run's order (``handretarget.export.several``).

The dataset is rebuilt whole when a run finished a video, and replaces the previous one only once the new one
is complete; a run that finished nothing leaves an existing dataset as it is.
"""

from __future__ import annotations

import shutil
import uuid
from pathlib import Path

from handretarget.dataset.tasks import VideoTask
from handretarget.export import export_recordings
from handretarget.record import RecordingStore

DATASET_DIR = "lerobot"


def recording_of(task: VideoTask) -> tuple[RecordingStore, str]:
    """The one recording a finished lerobot task holds."""
    store = RecordingStore(task.output)
    ids = store.ids()
    if len(ids) != 1:
        raise FileNotFoundError(f"{task.output}: expected one recording, found {len(ids)}")
    return store, ids[0]


def export_dataset(tasks: list[VideoTask], out: Path, *, rebuild: bool) -> dict | None:
    """Export the finished tasks' recordings to ``out/lerobot``; its summary, or None when nothing is done or
    the dataset is there and ``rebuild`` is False."""
    done = [t for t in tasks if t.done]
    target = Path(out) / DATASET_DIR
    if not done or (target.is_dir() and not rebuild):
        return None
    sources = [recording_of(t) for t in done]
    old = target.with_name(f".{DATASET_DIR}.old-{uuid.uuid4().hex[:8]}")
    if target.exists():
        target.rename(old)
    try:
        summary = export_recordings(sources, "lerobot", target)
    except BaseException:
        if old.exists():
            shutil.rmtree(target, ignore_errors=True)
            old.rename(target)
        raise
    shutil.rmtree(old, ignore_errors=True)
    summary["videos"] = [t.name for t in done]
    return summary
