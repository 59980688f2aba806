"""Writing one recording: the only writer of its database, holding its lock until it closes.

Every method commits before it returns, so what a caller has been told is written is on disk; a write that
fails (a full disk, an unwritable file) leaves nothing of itself and raises StorageError. After such a
failure call ``abandon``: the recording is then left as a crash would leave it, and the next open recovers
its episode at the last frame written.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sqlite3
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from handretarget.errors import InvalidInput, StorageError
from handretarget.record.database import (
    DB_NAME,
    DDL,
    INSERT_FRAME,
    connect,
    frame_row,
    storage_errors,
    transaction,
)
from handretarget.record.frame import FrameRecord
from handretarget.record.lock import LOCK_NAME, WriterLock
from handretarget.record.meta import RecordingMeta, config_hash


class RecordingWriter:
    """Thread-safe; one episode is open at a time, and frames go to it."""

    def __init__(self, directory: Path, recording_id: str, db: sqlite3.Connection, lock: WriterLock,
                 clock: Callable[[], float]):  # fmt: skip
        self.directory, self.id = directory, recording_id
        self._db: sqlite3.Connection | None = db
        self._lock = lock
        self._clock = clock
        self._mutex = threading.Lock()
        self.episode: int | None = None  # the open episode's index
        self._next_episode = 0
        self._next_seq = 0

    @classmethod
    def create(cls, directory: Path, recording_id: str, meta: RecordingMeta, *, synchronous: str = "FULL",
               clock: Callable[[], float] = time.time) -> RecordingWriter:  # fmt: skip
        """A new recording in ``directory``, which must not exist yet (its parent must). StorageError when it
        cannot be written; nothing is left behind then."""
        made, lock, db = False, None, None
        try:
            with storage_errors(f"recording {recording_id}: cannot be created in {directory.parent}"):
                directory.mkdir()
                made = True
                lock = WriterLock.try_acquire(directory / LOCK_NAME)
                if lock is None:
                    raise StorageError(f"recording {recording_id}: another writer holds {directory}")
                db = connect(directory / DB_NAME, readonly=False, synchronous=synchronous)
                db.executescript(DDL)
                with transaction(db):
                    db.execute(
                        "INSERT INTO recording (id, created, robot, joint_names, config_hash, config, operator, "
                        "calibration, source) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                        (recording_id, clock(), meta.robot, json.dumps(list(meta.joint_names)),
                         config_hash(meta.config), meta.config, meta.operator, meta.calibration, meta.source),
                    )  # fmt: skip
        except BaseException:
            if db is not None:
                db.close()
            if lock is not None:
                lock.release()
            if made:
                shutil.rmtree(directory, ignore_errors=True)
            raise
        return cls(directory, recording_id, db, lock, clock)

    @property
    def closed(self) -> bool:
        return self._db is None

    def _live(self) -> sqlite3.Connection:
        if self._db is None:
            raise InvalidInput(f"recording {self.id}: stopped; start a new recording")
        return self._db

    def begin_episode(self, task: str) -> int:
        """Open a new episode (closing the open one as stopped); its index."""
        with self._mutex:
            db = self._live()
            index, now = self._next_episode, self._clock()
            with storage_errors(f"recording {self.id}: episode {index} not started"), transaction(db):
                if self.episode is not None:
                    db.execute("UPDATE episodes SET closed = ?, closed_by = 'stop' WHERE idx = ?", (now, self.episode))
                db.execute("INSERT INTO episodes (idx, task, started) VALUES (?, ?, ?)", (index, task, now))
            self.episode, self._next_episode, self._next_seq = index, index + 1, 0
            return index

    def end_episode(self) -> int | None:
        """Close the open episode as stopped; its index, or None when none was open."""
        with self._mutex:
            db = self._live()
            if self.episode is None:
                return None
            with storage_errors(f"recording {self.id}: episode {self.episode} not stopped"), transaction(db):
                db.execute("UPDATE episodes SET closed = ?, closed_by = 'stop' WHERE idx = ?",
                           (self._clock(), self.episode))  # fmt: skip
            index, self.episode = self.episode, None
            return index

    def append(self, frames: Sequence[FrameRecord]) -> list[int]:
        """Write frames to the open episode in one transaction; on return they are on disk. Their seqs.

        InvalidInput when no episode is open; StorageError when they cannot be written (then none is)."""
        with self._mutex:
            db = self._live()
            if self.episode is None:
                raise InvalidInput(f"recording {self.id}: no open episode to write frames to")
            rows = [frame_row(self.episode, self._next_seq + i, f) for i, f in enumerate(frames)]
            with storage_errors(f"recording {self.id}: frame not written"), transaction(db):
                db.executemany(INSERT_FRAME, rows)
            seqs = list(range(self._next_seq, self._next_seq + len(rows)))
            self._next_seq += len(rows)
            return seqs

    def close(self) -> None:
        """Close the open episode and the recording as stopped, and let go of the lock; again: nothing."""
        with self._mutex:
            if self._db is None:
                return
            try:
                with storage_errors(f"recording {self.id}: not closed cleanly"), transaction(self._db):
                    now = self._clock()
                    if self.episode is not None:
                        self._db.execute("UPDATE episodes SET closed = ?, closed_by = 'stop' WHERE idx = ?",
                                         (now, self.episode))  # fmt: skip
                    self._db.execute("UPDATE recording SET stopped = ?, stopped_by = 'stop'", (now,))
            finally:
                self._release()

    def abandon(self) -> None:
        """Let go without writing anything more, as a crash would; the next open recovers the rest."""
        with self._mutex:
            self._release()

    def _release(self) -> None:
        if self._db is not None:
            with contextlib.suppress(sqlite3.Error):
                self._db.close()
            self._db = None
        self._lock.release()
        self.episode = None
