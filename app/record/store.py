"""A directory of recordings: ``<root>/<id>/recording.sqlite``, one database per recording.

The server keeps its recordings in ``<data_dir>/recordings``; ``handretarget record -o DIR`` writes the same
layout, so ``handretarget recordings DIR`` and ``GET /v1/recordings`` read either. Every path is built from a
checked id and resolved under the root (``handretarget.record.paths``).
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

from handretarget.errors import RetargetError, StorageError, UnknownRecording
from handretarget.record.database import DB_NAME, connect, recover, storage_errors
from handretarget.record.lock import LOCK_NAME, WriterLock
from handretarget.record.meta import RecordingInfo, RecordingMeta
from handretarget.record.paths import check_id, is_id, new_id, resolve_under
from handretarget.record.reader import RecordingReader
from handretarget.record.writer import RecordingWriter

log = logging.getLogger(__name__)


class RecordingStore:
    def __init__(self, root: str | Path, *, synchronous: str = "FULL"):
        self.root = Path(root).expanduser()
        self.synchronous = synchronous

    def create(self, meta: RecordingMeta) -> RecordingWriter:
        """A new recording with a fresh id; StorageError when the directory cannot be written."""
        with storage_errors(f"recordings: cannot create {self.root}"):
            self.root.mkdir(parents=True, exist_ok=True)
        recording_id = new_id()
        return RecordingWriter.create(resolve_under(self.root, recording_id), recording_id, meta,
                                      synchronous=self.synchronous)  # fmt: skip

    def path(self, recording_id: str) -> Path:
        """The recording's directory; UnknownRecording when there is none, InvalidInput for a bad id or path."""
        directory = resolve_under(self.root, check_id(recording_id))
        if not directory.is_dir() or not resolve_under(directory, DB_NAME).is_file():
            raise UnknownRecording(f"recording: no stored recording {recording_id!r}")
        return directory

    def reader(self, recording_id: str) -> RecordingReader:
        """The recording, read-only, after closing what a dead writer left open."""
        self.recover(recording_id)
        return RecordingReader(self.path(recording_id))

    def recover(self, recording_id: str) -> int:
        """Close as ``recovered`` the episodes a dead writer left open; how many. Nothing while a live writer
        holds the recording, nor where it cannot be written (a reader then sees them open)."""
        directory = self.path(recording_id)
        try:
            lock = WriterLock.try_acquire(directory / LOCK_NAME)
        except OSError:
            return 0
        if lock is None:
            return 0
        try:
            with storage_errors(f"recording {recording_id}: not recovered"):
                db = connect(directory / DB_NAME, readonly=False)
                try:
                    n = recover(db)
                finally:
                    db.close()
        except StorageError as exc:
            log.warning("%s", exc)
            return 0
        finally:
            lock.release()
        if n:
            log.warning("recording %s: %d episode(s) a dead writer left open closed as recovered", recording_id, n)
        return n

    def ids(self) -> list[str]:
        """Every recording id in the root (symlinks and other names are passed over)."""
        if not self.root.is_dir():
            return []
        return sorted(p.name for p in self.root.iterdir() if is_id(p.name) and not p.is_symlink()
                      and (p / DB_NAME).is_file())  # fmt: skip

    def recover_all(self) -> int:
        return sum(self._quietly(self.recover, i) or 0 for i in self.ids())

    def list(self) -> list[RecordingInfo]:
        """Every readable recording, oldest first; an unreadable one is logged and left out."""
        found = []
        for recording_id in self.ids():
            info = self._quietly(self.info, recording_id)
            if info is not None:
                found.append(info)
        return sorted(found, key=lambda r: r.created)

    def info(self, recording_id: str) -> RecordingInfo:
        with self.reader(recording_id) as rec:
            return rec.info()

    def delete(self, recording_id: str) -> None:
        """Remove it; StorageError while a live writer holds it (stop it first)."""
        directory = self.path(recording_id)
        with storage_errors(f"recording {recording_id}: not deleted"):
            lock = WriterLock.try_acquire(directory / LOCK_NAME)
            if lock is None:
                raise StorageError(f"recording {recording_id}: a writer still holds it; stop it first")
            try:
                shutil.rmtree(directory)
            finally:
                lock.release()

    @staticmethod
    def _quietly(fn, recording_id: str):
        try:
            return fn(recording_id)
        except RetargetError as exc:
            log.warning("recording %s: %s", recording_id, exc)
            return None
