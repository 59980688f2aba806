"""Recordings as training datasets: LeRobot v3.0 (parquet + mp4) or ACT-style HDF5 (one file per episode).

Closed episodes only (an open one is still growing), and in each the frames that carry a command. The output
directory must be new or empty; it is written beside its place and moved there whole (``output``).

- ``export_recording``: one recording → one dataset directory; ``export_recordings`` (``several``): several
  recordings of one robot → one dataset, their episodes numbered across them;
- ``episodes``: what is taken from the recording, and what ``observation.state`` means;
- ``lerobot`` / ``hdf5``: the two layouts, each module's docstring the layout as written.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

from handretarget.errors import InvalidInput
from handretarget.export.episodes import estimate_fps, load_episodes
from handretarget.export.output import check_output, staged_output
from handretarget.export.several import export_recordings
from handretarget.record import RecordingStore

__all__ = ["FORMATS", "export_recording", "export_recordings"]

FORMATS = ("hdf5", "lerobot")  # each written by handretarget.export.<format>.write_<format>


def writer(fmt: str) -> Callable:
    """The writer of format ``fmt``, imported only when asked for: its packages are the ``[export]`` extra."""
    if fmt not in FORMATS:
        raise InvalidInput(f"export: format {fmt!r} is not one of {list(FORMATS)}")
    return getattr(importlib.import_module(f"handretarget.export.{fmt}"), f"write_{fmt}")


def export_recording(
    store: RecordingStore,
    recording_id: str,
    fmt: str,
    out: Path,
    *,
    episodes: list[int] | None = None,
    fps: int | None = None,
    camera: str = "camera",
) -> dict:
    """Export and return a summary (format, output, recording, episodes, frames, fps).

    InvalidInput: an unknown format, an open or unknown episode, an output directory not new or empty;
    UnknownRecording: no such recording (a malformed id is InvalidInput before any path is built)."""
    write = writer(fmt)
    if not camera.replace("_", "").isalnum():
        raise InvalidInput(f"export: camera name {camera!r} must be letters, digits and _")
    out = Path(out).expanduser()
    check_output(out)
    with store.reader(recording_id) as rec:
        info = rec.info()
        chosen = load_episodes(rec, episodes)
        rate = fps or estimate_fps(chosen)
        with staged_output(out) as staging:
            write(rec, info, chosen, rate, staging, camera=camera)
    return {
        "format": fmt,
        "output": str(out.absolute()),
        "recording": info.id,
        "episodes": [ep.index for ep in chosen],
        "frames": sum(ep.length for ep in chosen),
        "fps": rate,
    }
