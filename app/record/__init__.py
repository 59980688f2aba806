"""Crash-safe recordings of teleoperation: what the server answered is on disk.

A recording is one SQLite database (WAL, ``synchronous=FULL``) holding its header (robot, joint names, config
hash, operator, calibration), its episodes (task text, start, close, closed by stop or recovery) and their
frames (camera JPEG as received, the human input, the robot command, the solver's status). Each frame is
committed before its answer leaves the server; a writer that dies leaves its open episode to be closed as
``recovered`` at its last frame by the next open.

- ``RecordingStore``: the directory of recordings (create, read, list, delete);
- ``RecordingWriter``: one recording being written; ``RecordingReader``: one being read (``reader`` module
  docstring: how an exporter uses it);
- ``FrameRecord`` / ``StoredFrame``: one frame, written and read back.
"""

from handretarget.record.frame import FrameRecord, HumanInput, SolverStatus, StoredFrame
from handretarget.record.meta import EpisodeInfo, RecordingInfo, RecordingMeta, config_json
from handretarget.record.paths import ID_PATTERN, check_id, resolve_under
from handretarget.record.reader import EpisodeArrays, RecordingReader
from handretarget.record.store import RecordingStore
from handretarget.record.writer import RecordingWriter

__all__ = [
    "ID_PATTERN", "EpisodeArrays", "EpisodeInfo", "FrameRecord", "HumanInput", "RecordingInfo", "RecordingMeta",
    "RecordingReader", "RecordingStore", "RecordingWriter", "SolverStatus", "StoredFrame", "check_id",
    "config_json", "resolve_under",
]  # fmt: skip
