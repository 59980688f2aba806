"""What PyBullet's C code prints: kept off stdout, and read for the reason it gives when it refuses a URDF.

PyBullet prints its URDF and mesh warnings and errors from C, on the process's stdout (where the CLI's JSON
goes), and raises only "Cannot load URDF file." whatever the cause: the cause is in what it printed. While a
load runs, anything else the process writes to file descriptor 1 goes to stderr with it (the service and the
commands write nothing there but their final JSON).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import threading
from collections.abc import Iterator

_MARKER = re.compile(r"b3(?:Error|Warning|Printf)\[[^\]]*\]:\s*")  # "b3Error[file.cpp,121]:" before each piece
_CAUSE = re.compile(r"error|invalid|cannot|could not|failed|not found|missing|unknown|unsupported", re.IGNORECASE)
_NO_INERTIAL = "No inertial data for link"  # SimHand says this itself, once, with the mass it gives instead
_REDIRECT = threading.Lock()  # file descriptors are the process's: two threads redirecting at once would mix them


@contextlib.contextmanager
def c_output_to_stderr(captured: list[str]) -> Iterator[None]:
    """While it runs, what is written to file descriptor 1 (where PyBullet's C code prints) goes to a temporary
    file; then it is appended to ``captured`` (one string) and passed on to stderr, less PyBullet's per-link
    inertial warnings. File descriptor 2 is left alone, so another thread's log lines go where they go."""
    with _REDIRECT, tempfile.TemporaryFile() as tmp:
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            os.dup2(tmp.fileno(), 1)
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode(errors="replace")
            captured.append(text)
            view = memoryview(_without_inertial_warnings(text).encode())
            while view:  # os.write may write less than it is given
                view = view[os.write(2, view) :]


def _without_inertial_warnings(text: str) -> str:
    """``text`` less each "No inertial data for link" warning and the link name PyBullet prints after it."""
    pieces = _MARKER.split(text)
    kept, skip = [pieces[0]], False
    markers = _MARKER.findall(text)
    for marker, piece in zip(markers, pieces[1:], strict=True):
        if _NO_INERTIAL in piece:
            skip = True
            continue
        if skip:  # the link's name, then whatever followed it on the line
            skip = False
            piece = piece.partition("\n")[2] if "\n" in piece else ""
            kept.append(piece)
            continue
        kept.append(marker + piece)
    return "".join(kept)


def pybullet_cause(output: str, last: int = 4, most: int = 8) -> str:
    """The lines of PyBullet's printed ``output`` that say what went wrong (errors, invalid or missing things);
    its ``last`` lines where none does. One line, pieces joined by '; '."""
    lines = [line.strip() for line in _MARKER.sub(" ", output).splitlines()]
    lines = [line for line in lines if line and not line.startswith("pybullet build time")]
    relevant = [line for line in lines if _CAUSE.search(line)] or lines[-last:]
    return "; ".join(list(dict.fromkeys(relevant))[:most]) or "it printed no reason"
