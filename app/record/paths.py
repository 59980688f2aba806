"""Recording ids and the paths they name: every path is resolved under the store's root or refused.

Ids are generated (uuid4 hex), never chosen by a client, and checked against a strict pattern wherever one
comes in, so an id can never be ``..``, absolute, or carry a separator. Symlinks inside the root are refused
outright: a recording directory or file that resolves anywhere but its own place is not ours to read, write
or delete.
"""

from __future__ import annotations

import re
import uuid
from pathlib import Path

from handretarget.errors import InvalidInput

ID_PATTERN = r"^[0-9a-f]{32}$"
_ID = re.compile(ID_PATTERN)


def new_id() -> str:
    return uuid.uuid4().hex


def is_id(name: str) -> bool:
    return isinstance(name, str) and _ID.fullmatch(name) is not None


def check_id(recording_id: str) -> str:
    """The id, or InvalidInput: 32 lower-case hex digits (what ``new_id`` makes)."""
    if not is_id(recording_id):
        raise InvalidInput(f"recording: {recording_id!r} is not a recording id (32 lower-case hex digits)")
    return recording_id


def resolve_under(root: Path, *parts: str) -> Path:
    """``root/parts...`` when it is a path strictly inside ``root`` and no part of it below ``root`` is a
    symlink; InvalidInput otherwise. ``root`` itself may be a symlink (the operator's choice of disk)."""
    base = root.resolve()
    path = base
    for part in parts:
        if not part or Path(part).is_absolute() or Path(part).name != part or part in (".", ".."):
            raise InvalidInput(f"path: {part!r} is not a plain file name inside {base}")
        path = path / part
        if path.is_symlink():
            raise InvalidInput(f"path: {path} is a symlink; the recordings directory takes none")
    if path == base or not path.resolve().is_relative_to(base):
        raise InvalidInput(f"path: {path} is not inside {base}")
    return path
