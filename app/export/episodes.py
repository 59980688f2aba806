"""The episodes an export takes from a recording: closed ones only, and in each only the frames that carry a
command (a frame without one — no hand in the image — has no action to learn from, so it and its image are
left out together and data and video stay aligned).

``state`` is the previous frame's command: a recording holds what the robot was told, not where it was, and
the command in force when a frame came in is the best stand-in for the robot's state then. The first frame of
an episode takes its own command.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass, field

import cv2
import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.keypoints import KEYPOINT_NAMES
from handretarget.record import EpisodeInfo, RecordingReader

log = logging.getLogger(__name__)

DEFAULT_FPS = 30  # when no episode has two frames to measure a rate from


@dataclass(frozen=True, kw_only=True)
class ExportEpisode:
    index: int  # the episode's index in the recording
    task: str
    seq: np.ndarray  # (T,) int64, the recording's seq of each exported frame
    timestamp: np.ndarray  # (T,) float64 s since the epoch, server clock
    t: np.ndarray  # (T,) float64 s, the client's timestamps (a video's frame times); NaN where none
    action: np.ndarray  # (T, N) float64 rad, the command answered
    state: np.ndarray  # (T, N) float64 rad, the previous frame's command
    human: dict[str, np.ndarray] = field(default_factory=dict)  # kind → (T, *shape) float64, NaN where another kind
    has_image: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))  # (T,)
    source: tuple[str, int] | None = None  # (recording id, its episode index) when renumbered across recordings

    @property
    def length(self) -> int:
        return len(self.seq)


def select_episodes(rec: RecordingReader, wanted: list[int] | None) -> list[EpisodeInfo]:
    """The closed episodes asked for (all closed ones by default); InvalidInput for an open or unknown one."""
    every = {e.index: e for e in rec.episodes()}
    rid = rec.directory.name
    if wanted is None:
        still_open = [i for i, e in every.items() if e.closed is None]
        if still_open:
            log.warning("recording %s: episode(s) %s still recording; left out", rid, still_open)
        chosen = [e for e in every.values() if e.closed is not None]
        if not chosen:
            raise InvalidInput(f"recording {rid}: no closed episode to export (episodes: {sorted(every)})")
        return chosen
    chosen = []
    for i in dict.fromkeys(wanted):
        if i not in every:
            raise InvalidInput(f"recording {rid}: no episode {i}; it has {sorted(every)}")
        if every[i].closed is None:
            raise InvalidInput(f"recording {rid}: episode {i} is still recording; stop it before exporting")
        chosen.append(every[i])
    return chosen


def load_episode(rec: RecordingReader, episode: EpisodeInfo) -> ExportEpisode:
    a = rec.arrays(episode.index)
    keep = a.commanded
    action = a.qpos[keep]
    state = np.concatenate([action[:1], action[:-1]]) if len(action) else action.copy()
    human = {kind: values[keep] for kind, values in a.human.items() if keep.any()}
    return ExportEpisode(index=episode.index, task=episode.task, seq=a.seq[keep], timestamp=a.timestamp[keep],
                         t=a.t[keep], action=action, state=state, human=human,
                         has_image=a.has_image[keep])  # fmt: skip


def load_episodes(rec: RecordingReader, wanted: list[int] | None = None) -> list[ExportEpisode]:
    """The episodes to export, each with at least one commanded frame (an empty one is left out, logged)."""
    loaded = []
    for info in select_episodes(rec, wanted):
        ep = load_episode(rec, info)
        if ep.length == 0:
            log.warning("recording %s: episode %d has no commanded frame; left out", rec.directory.name, ep.index)
            continue
        loaded.append(ep)
    if not loaded:
        raise InvalidInput(f"recording {rec.directory.name}: the episodes chosen have no commanded frame")
    return loaded


def human_shapes(episodes: list[ExportEpisode]) -> dict[str, tuple[int, ...]]:
    """kind → per-frame shape, over every episode; InvalidInput when one kind changes shape."""
    shapes: dict[str, tuple[int, ...]] = {}
    for ep in episodes:
        for kind, values in ep.human.items():
            if shapes.setdefault(kind, values.shape[1:]) != values.shape[1:]:
                raise InvalidInput(f"human input {kind!r}: shape {values.shape[1:]} in episode {ep.index}, "
                                   f"{shapes[kind]} before; one export takes one shape per kind")  # fmt: skip
    return dict(sorted(shapes.items()))


def human_column(ep: ExportEpisode, kind: str, shape: tuple[int, ...]) -> np.ndarray:
    """(T, *shape) float64: the episode's values of this kind, NaN where a frame has another (or none)."""
    return ep.human.get(kind, np.full((ep.length, *shape), np.nan))


def human_names(kind: str, shape: tuple[int, ...]) -> list[str]:
    """A name per flattened value: ``index_tip.x`` for keypoints, ``<kind>_<i>`` otherwise."""
    if kind == "keypoints" and shape == (len(KEYPOINT_NAMES), 3):
        return [f"{name}.{axis}" for name in KEYPOINT_NAMES for axis in "xyz"]
    return [f"{kind}_{i}" for i in range(int(np.prod(shape)))]


def estimate_fps(episodes: list[ExportEpisode]) -> int:
    """The frame rate as the median interval between consecutive exported frames, rounded to a whole number
    (LeRobot's ``fps`` is one); DEFAULT_FPS when no episode has two frames.

    An episode's intervals come from the client's timestamps when every frame has one and they increase (a
    video's frame times: ``handretarget record`` solves faster or slower than the video ran), else from the
    server's clock."""
    gaps = []
    for ep in episodes:
        client = np.diff(ep.t)
        gaps.append(client if np.isfinite(ep.t).all() and (client > 0).all() else np.diff(ep.timestamp))
    pooled = np.concatenate(gaps) if gaps else np.zeros(0)
    pooled = pooled[pooled > 0]
    if len(pooled) == 0:
        return DEFAULT_FPS
    return max(1, round(1.0 / float(np.median(pooled))))


def has_video(rec: RecordingReader, episodes: list[ExportEpisode]) -> bool:
    """Whether every exported frame has its image; a recording where only some have one exports no video."""
    with_image = sum(int(ep.has_image.sum()) for ep in episodes)
    total = sum(ep.length for ep in episodes)
    if 0 < with_image < total:
        log.warning("recording %s: %d of %d exported frames have no image; the export carries no video",
                    rec.directory.name, total - with_image, total)  # fmt: skip
    return with_image == total


def decoded_images(rec: RecordingReader, ep: ExportEpisode) -> Iterator[np.ndarray]:
    """(H, W, 3) uint8 RGB for each exported frame of the episode, in order; InvalidInput for an image that
    does not decode."""
    wanted = set(ep.seq.tolist())
    for seq, data in rec.images(ep.index):
        if seq not in wanted:
            continue
        bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
        if bgr is None:
            raise InvalidInput(f"recording {rec.directory.name}: episode {ep.index} frame {seq}: image does not decode")
        yield cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
