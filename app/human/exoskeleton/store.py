"""Calibrations kept per operator: one JSON file each in a data directory, chosen later by id.

Files are written to a temporary name and renamed, so a crash never leaves half a calibration behind; ids are
``<operator>-<random>``, so a directory listing groups them by operator.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import threading
from pathlib import Path

from handretarget.errors import InvalidInput, StorageError, UnknownCalibration
from handretarget.human.exoskeleton.calibration import Calibration

_ID = re.compile(r"^[A-Za-z0-9_.-]{1,80}$")
_OPERATOR = re.compile(r"^[A-Za-z0-9_.-]{0,40}$")


class CalibrationStore:
    def __init__(self, directory: str | os.PathLike):
        self.directory = Path(directory)
        self._lock = threading.Lock()

    def _path(self, calibration_id: str) -> Path:
        if not _ID.match(calibration_id):
            raise InvalidInput(f"calibration: {calibration_id!r} is not a calibration id (letters, digits, _ . -)")
        return self.directory / f"{calibration_id}.json"

    def save(self, calibration: Calibration) -> str:
        """Store it; returns its new id. StorageError when it cannot be written (nothing is stored then)."""
        if not _OPERATOR.match(calibration.operator):
            raise InvalidInput(f"operator: {calibration.operator!r}: at most 40 letters, digits, _ . -")
        tmp = None
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            with self._lock:
                while True:  # a new id, never one on disk
                    calibration_id = f"{calibration.operator or 'operator'}-{secrets.token_hex(8)}"
                    path = self._path(calibration_id)
                    if not path.exists():
                        break
                tmp = path.with_suffix(".tmp")
                tmp.write_text(json.dumps(calibration.to_json()))
                os.replace(tmp, path)
        except OSError as exc:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    tmp.unlink(missing_ok=True)
            raise StorageError(f"calibration: could not be stored in {self.directory} ({exc.strerror})") from None
        return calibration_id

    def get(self, calibration_id: str) -> Calibration:
        path = self._path(calibration_id)
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            raise UnknownCalibration(f"calibration: no stored calibration {calibration_id!r}") from None
        except (OSError, ValueError) as exc:
            raise InvalidInput(f"calibration {calibration_id!r}: unreadable ({exc})") from None
        return Calibration.from_json(data)

    def ids(self, operator: str | None = None) -> list[str]:
        """Every stored id, or those of one operator (as stored: "" for anonymous calibrations)."""
        if not self.directory.is_dir():
            return []
        names = sorted(p.stem for p in self.directory.glob("*.json"))
        return [n for n in names if operator is None or self._operator(n) == operator]

    def _operator(self, calibration_id: str) -> str | None:
        try:
            return str(json.loads(self._path(calibration_id).read_text()).get("operator", ""))
        except (OSError, ValueError, AttributeError):
            return None

    def delete(self, calibration_id: str) -> None:
        try:
            self._path(calibration_id).unlink()
        except FileNotFoundError:
            raise UnknownCalibration(f"calibration: no stored calibration {calibration_id!r}") from None
