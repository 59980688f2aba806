"""The export's output directory: written in full beside it, then moved into place, so a failed or
interrupted export leaves no half-written dataset under the name asked for.

Every path inside it is built from integers and fixed names (``episode_000003.hdf5``,
``data/chunk-000/file-000.parquet``), never from anything stored in the recording.
"""

from __future__ import annotations

import contextlib
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path

from handretarget.errors import InvalidInput


def check_output(out: Path) -> None:
    """InvalidInput unless ``out`` is absent or an empty directory."""
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise InvalidInput(f"output: {out} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        raise InvalidInput(f"output: {out} exists and is not empty; name a new or empty directory")


@contextlib.contextmanager
def staged_output(out: Path) -> Iterator[Path]:
    """A fresh directory beside ``out`` to write into; moved to ``out`` when the block ends without error,
    removed when it raises."""
    out = Path(out).expanduser().absolute()
    check_output(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = out.parent / f".{out.name}.partial-{uuid.uuid4().hex[:8]}"
    staging.mkdir()
    try:
        yield staging
        check_output(out)  # nobody filled it meanwhile
        if out.is_dir():
            out.rmdir()
        staging.rename(out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
