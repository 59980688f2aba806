"""Reading a recording back: the header, the episodes, and each episode's frames, one by one or as arrays.

This is what an exporter (LeRobot parquet + mp4, HDF5) builds on::

    from handretarget.record import RecordingStore

    store = RecordingStore("~/.handretarget/recordings")
    with store.reader(recording_id) as rec:
        info = rec.info()                          # robot, joint_names (qpos columns), config_hash, operator …
        for episode in rec.episodes(closed_only=True):
            a = rec.arrays(episode.index)          # qpos (T, N), timestamp (T,), human["keypoints"] (T, 21, 3) …
            for seq, jpeg in rec.images(episode.index):
                ...                                # encode the video here: the episode is closed, no frame comes

Export only closed episodes: an open one belongs to a live writer and is still growing (its video would be
cut short). A reader never blocks the writer, and sees the frames committed when its query ran.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handretarget.errors import UnknownRecording
from handretarget.record.database import DB_NAME, check_schema, connect, select_frames, storage_errors, stored_frame
from handretarget.record.frame import StoredFrame
from handretarget.record.meta import EpisodeInfo, RecordingInfo


@dataclass(frozen=True, kw_only=True)
class EpisodeArrays:
    """One episode as columns, row i = the frame with seq i. NaN marks what a frame lacks."""

    seq: np.ndarray  # (T,) int64
    timestamp: np.ndarray  # (T,) float64 s since the epoch, server clock
    t: np.ndarray  # (T,) float64 the client's timestamps; NaN where none was sent
    client_seq: np.ndarray  # (T,) float64 the client's seq (exact below 2**53); NaN where none
    qpos: np.ndarray  # (T, N) float64 rad, joint_names order; NaN rows where no command was answered
    commanded: np.ndarray  # (T,) bool: the frame has a command
    converged: np.ndarray  # (T,) bool (False where no solve ran)
    cost: np.ndarray  # (T,) float64, NaN where none
    iterations: np.ndarray  # (T,) int64, 0 where no solve ran
    solve_ms: np.ndarray  # (T,) float64, NaN where no solve ran
    has_image: np.ndarray  # (T,) bool: the frame carries its camera image (``RecordingReader.images``)
    human_kind: np.ndarray  # (T,) str: keypoints | joint_angles | exo_poses, '' where no hand
    human: dict[str, np.ndarray] = field(default_factory=dict)  # kind → (T, *shape), NaN where another kind
    reason: list[str | None] = field(default_factory=list)  # why a frame has no command


class RecordingReader:
    """One recording, opened read-only. Use as a context manager, or call ``close``."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)
        path = self.directory / DB_NAME
        if not path.is_file():
            raise UnknownRecording(f"recording: no stored recording {self.directory.name!r}")
        with storage_errors(f"recording {self.directory.name}"):
            self._db = connect(path, readonly=True)
            try:
                self._renamed = check_schema(self._db, path)
            except BaseException:
                self._db.close()
                raise

    def __enter__(self) -> RecordingReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    def info(self) -> RecordingInfo:
        """The header and every episode with its frame count, read in one snapshot."""
        with storage_errors(f"recording {self.directory.name}"):
            self._db.execute("BEGIN")
            try:
                row = self._db.execute(
                    "SELECT id, created, robot, joint_names, config_hash, config, operator, calibration, source, "
                    "stopped, stopped_by FROM recording"
                ).fetchone()
                episodes = self._episodes()
            finally:
                self._db.execute("COMMIT")
        keys = ("id", "created", "robot", "joint_names", "config_hash", "config", "operator", "calibration",
                "source", "stopped", "stopped_by")  # fmt: skip
        values = dict(zip(keys, row, strict=True))
        values["joint_names"] = json.loads(values["joint_names"])
        return RecordingInfo(**values, episodes=episodes)

    def episodes(self, *, closed_only: bool = False) -> list[EpisodeInfo]:
        """In index order; ``closed_only`` (what an exporter wants) leaves out an episode still recording."""
        with storage_errors(f"recording {self.directory.name}"):
            episodes = self._episodes()
        return [e for e in episodes if e.closed is not None or not closed_only]

    def _episodes(self) -> list[EpisodeInfo]:
        rows = self._db.execute(
            "SELECT e.idx, e.task, e.started, e.closed, e.closed_by, COUNT(f.seq) FROM episodes e "
            "LEFT JOIN frames f ON f.episode = e.idx GROUP BY e.idx ORDER BY e.idx"
        ).fetchall()
        keys = ("index", "task", "started", "closed", "closed_by", "frames")
        return [EpisodeInfo(**dict(zip(keys, r, strict=True))) for r in rows]

    def _check_episode(self, episode: int) -> None:
        if self._db.execute("SELECT 1 FROM episodes WHERE idx = ?", (episode,)).fetchone() is None:
            raise UnknownRecording(f"recording {self.directory.name}: no episode {episode}")

    def frames(self, episode: int) -> Iterator[StoredFrame]:
        """Every frame of the episode in seq order, images included, read lazily."""
        return self._frames(episode, images=True)

    def _frames(self, episode: int, images: bool) -> Iterator[StoredFrame]:
        with storage_errors(f"recording {self.directory.name}"):
            self._check_episode(episode)
            cursor = self._db.execute(f"{select_frames(images)} WHERE episode = ? ORDER BY seq", (episode,))
            for row in cursor:
                yield stored_frame(row, self._renamed)

    def images(self, episode: int) -> Iterator[tuple[int, bytes]]:
        """(seq, encoded image as received) for each frame of the episode that has one, in seq order."""
        with storage_errors(f"recording {self.directory.name}"):
            self._check_episode(episode)
            cursor = self._db.execute(
                "SELECT seq, image FROM frames WHERE episode = ? AND image IS NOT NULL ORDER BY seq", (episode,)
            )
            yield from cursor

    def arrays(self, episode: int) -> EpisodeArrays:
        """The episode's frames as columns (images left out: ``images`` streams them)."""
        n_joints = len(self.info().joint_names)
        rows = list(self._frames(episode, images=False))  # one episode's numbers in memory, not its video
        T = len(rows)
        qpos = np.full((T, n_joints), np.nan)
        human: dict[str, np.ndarray] = {}
        for i, f in enumerate(rows):
            if f.qpos is not None:
                qpos[i] = f.qpos
            if f.human is not None:
                if f.human.kind not in human:
                    human[f.human.kind] = np.full((T, *f.human.values.shape), np.nan)
                human[f.human.kind][i] = f.human.values
        solved = [f.solver for f in rows]
        return EpisodeArrays(
            seq=np.array([f.seq for f in rows], dtype=np.int64),
            timestamp=np.array([f.timestamp for f in rows], dtype=np.float64),
            t=np.array([np.nan if f.t is None else f.t for f in rows], dtype=np.float64),
            client_seq=np.array([np.nan if f.client_seq is None else f.client_seq for f in rows], dtype=np.float64),
            qpos=qpos,
            commanded=np.array([f.qpos is not None for f in rows], dtype=bool),
            converged=np.array([s is not None and s.converged for s in solved], dtype=bool),
            cost=np.array([np.nan if s is None or s.cost is None else s.cost for s in solved], dtype=np.float64),
            iterations=np.array([0 if s is None else s.iterations for s in solved], dtype=np.int64),
            solve_ms=np.array([np.nan if s is None else s.ms for s in solved], dtype=np.float64),
            has_image=np.array([f.image is not None for f in rows], dtype=bool),
            human_kind=np.array(["" if f.human is None else f.human.kind for f in rows], dtype=str),
            human=human,
            reason=[f.reason for f in rows],
        )
