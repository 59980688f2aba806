"""Several recordings exported as one dataset: each one's closed episodes, in the order given, numbered 0, 1, …
across them (``handretarget dataset --format lerobot`` records one recording per video, one episode each).

One dataset holds one action space, so every recording must have the same robot, joints and config hash.
The writers read images through ``RecordingSet``, which opens one recording at a time.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

from handretarget.errors import InvalidInput
from handretarget.export.episodes import ExportEpisode, estimate_fps, load_episodes
from handretarget.export.output import check_output, staged_output
from handretarget.record import RecordingInfo, RecordingStore


class RecordingSet:
    """What the writers read from a recording (``directory``, ``images``), for episodes renumbered across
    several recordings: episode i's images come from its own recording."""

    def __init__(self, directory: Path, sources: list[tuple[RecordingStore, str, int]]):
        self.directory = Path(directory)
        self._sources = sources  # export index → (store, recording id, episode index in it)

    def images(self, index: int) -> Iterator[tuple[int, bytes]]:
        store, recording_id, episode = self._sources[index]
        with store.reader(recording_id) as rec:
            yield from rec.images(episode)


def export_recordings(sources: list[tuple[RecordingStore, str]], fmt: str, out: Path, *, fps: int | None = None,
                      camera: str = "camera") -> dict:  # fmt: skip
    """Every closed episode of each (store, recording id) into one dataset at ``out`` (new or empty); a summary
    (format, output, recordings, episodes, frames, fps). InvalidInput where the recordings' robots differ."""
    from handretarget.export import writer  # the package imports this module

    write = writer(fmt)
    if not sources:
        raise InvalidInput("export: no recording to export")
    out = Path(out).expanduser()
    check_output(out)
    episodes: list[ExportEpisode] = []
    where: list[tuple[RecordingStore, str, int]] = []
    first: RecordingInfo  # the first recording's, which every other must match
    for i, (store, recording_id) in enumerate(sources):
        with store.reader(recording_id) as rec:
            info = rec.info()
            if i == 0:
                first = info
            if (info.robot, info.joint_names, info.config_hash) != (first.robot, first.joint_names, first.config_hash):
                raise InvalidInput(f"export: recording {info.id} is of {info.robot} (config {info.config_hash[:8]}), "
                                   f"recording {first.id} of {first.robot} (config {first.config_hash[:8]}); "
                                   "one dataset takes one robot and config")  # fmt: skip
            for ep in load_episodes(rec):
                where.append((store, recording_id, ep.index))
                episodes.append(replace(ep, index=len(episodes), source=(recording_id, ep.index)))
    rate = fps or estimate_fps(episodes)
    with staged_output(out) as staging:
        write(RecordingSet(out, where), replace(first, id=""), episodes, rate, staging, camera=camera)
    return {
        "format": fmt,
        "output": str(out.absolute()),
        "recordings": [recording_id for _, recording_id in sources],
        "episodes": len(episodes),
        "frames": sum(ep.length for ep in episodes),
        "fps": rate,
    }
