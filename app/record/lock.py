"""The writer's lock: an exclusive ``flock`` on a file beside the database, held for as long as a writer
writes. The kernel drops it when the process ends, however it ends (SIGKILL, a power cut ends everything), so
a free lock on a recording with open episodes means the writer died and left them; a held one means a live
writer whose open episode is still growing and must not be closed by a reader.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from pathlib import Path

LOCK_NAME = "writer.lock"


class WriterLock:
    def __init__(self, fd: int):
        self._fd: int | None = fd

    @classmethod
    def try_acquire(cls, path: Path) -> WriterLock | None:
        """The lock, or None when another writer (this process or another) holds it. OSError when the file
        cannot be opened or made (an unwritable directory)."""
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return None
        except BaseException:
            os.close(fd)
            raise
        return cls(fd)

    def release(self) -> None:
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._fd)  # closing the last descriptor drops the flock
            self._fd = None
