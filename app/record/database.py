"""The SQLite file of one recording: its schema, how it is opened, frames to rows and back, and the recovery
of episodes a dead writer left open.

The writer opens it in WAL mode with ``synchronous=FULL`` and commits each frame in its own transaction
before the server answers the frame: a commit is on disk (fsynced) when it returns, and a process killed at
any point leaves every committed frame readable and no half-written one. Readers open it read-only and see
the last committed frame while the writer goes on.
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from handretarget.errors import InvalidInput, StorageError
from handretarget.human.state import INPUT_KINDS, InputKind
from handretarget.record.frame import FrameRecord, HumanInput, SolverStatus, StoredFrame

DB_NAME = "recording.sqlite"
SCHEMA_VERSION = 2  # a writer creates this; a reader also reads the versions in _RENAMED_KINDS
# Version 1 stored an exoskeleton's world poses under the name of the {B3} fingertip_poses part; they read
# back under their own name. Nothing else differs, so a version-1 file is read as it is, never rewritten.
_RENAMED_KINDS: dict[int, dict[str, InputKind]] = {1: {"fingertip_poses": "exo_poses"}, SCHEMA_VERSION: {}}
SYNCHRONOUS = ("FULL", "NORMAL")  # NORMAL survives a killed process but not a power cut (measured: benchmarks)

_KINDS = ", ".join(f"'{k}'" for k in INPUT_KINDS)
DDL = f"""
CREATE TABLE recording (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    robot TEXT NOT NULL,
    joint_names TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    config TEXT NOT NULL,
    operator TEXT NOT NULL,
    calibration TEXT,
    source TEXT NOT NULL,
    stopped REAL,
    stopped_by TEXT CHECK (stopped_by IN ('stop', 'recovered'))
);
CREATE TABLE episodes (
    idx INTEGER PRIMARY KEY CHECK (idx >= 0),
    task TEXT NOT NULL,
    started REAL NOT NULL,
    closed REAL,
    closed_by TEXT CHECK (closed_by IN ('stop', 'recovered')),
    CHECK ((closed IS NULL) = (closed_by IS NULL))
);
CREATE TABLE frames (
    episode INTEGER NOT NULL REFERENCES episodes (idx),
    seq INTEGER NOT NULL CHECK (seq >= 0),
    timestamp REAL NOT NULL,
    t REAL,
    client_seq INTEGER,
    image BLOB,
    image_width INTEGER,
    image_height INTEGER,
    human_kind TEXT CHECK (human_kind IN ({_KINDS})),
    human_frame TEXT,
    human_shape TEXT,
    human BLOB,
    qpos BLOB,
    converged INTEGER,
    cost REAL,
    iterations INTEGER,
    solve_ms REAL,
    reason TEXT,
    check_result TEXT,
    UNIQUE (episode, seq)
);
PRAGMA user_version = {SCHEMA_VERSION};
"""

FRAME_COLUMNS = (
    "episode", "seq", "timestamp", "t", "client_seq", "image", "image_width", "image_height", "human_kind",
    "human_frame", "human_shape", "human", "qpos", "converged", "cost", "iterations", "solve_ms", "reason",
    "check_result",
)  # fmt: skip
INSERT_FRAME = f"INSERT INTO frames ({', '.join(FRAME_COLUMNS)}) VALUES ({', '.join('?' * len(FRAME_COLUMNS))})"


def select_frames(images: bool = True) -> str:
    """SELECT of every frame column; without ``images`` an image comes back as b'' (present) or None."""
    columns = [c if images or c != "image" else "CASE WHEN image IS NULL THEN NULL ELSE X'' END" for c in FRAME_COLUMNS]
    return f"SELECT {', '.join(columns)} FROM frames"


@contextlib.contextmanager
def storage_errors(what: str) -> Iterator[None]:
    """sqlite and OS errors as StorageError naming ``what`` and SQLite's own words ('database or disk is
    full', 'attempt to write a readonly database', 'Permission denied')."""
    try:
        yield
    except sqlite3.Error as exc:
        raise StorageError(f"{what}: {exc}") from exc
    except OSError as exc:
        raise StorageError(f"{what}: {exc.strerror or exc}") from exc


def connect(path: Path, *, readonly: bool, synchronous: str = "FULL") -> sqlite3.Connection:
    """Autocommit mode (``isolation_level=None``): every write goes through ``transaction``."""
    if readonly:
        db = sqlite3.connect(path.as_uri() + "?mode=ro", uri=True, isolation_level=None, check_same_thread=False)
    else:
        if synchronous not in SYNCHRONOUS:
            raise InvalidInput(f"synchronous: {synchronous!r} is not one of {list(SYNCHRONOUS)}")
        db = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False)
        try:
            mode = db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            if mode != "wal":
                raise StorageError(f"{path}: SQLite refused WAL mode here (journal_mode {mode!r})")
            db.execute(f"PRAGMA synchronous={synchronous}")
        except BaseException:
            db.close()
            raise
    db.execute("PRAGMA foreign_keys=ON")
    db.execute("PRAGMA busy_timeout=5000")  # a reader's recovery and the writer never wait on each other long
    return db


def check_schema(db: sqlite3.Connection, path: Path) -> dict[str, InputKind]:
    """The file's input kinds that read back under another name (none for the current version)."""
    version = db.execute("PRAGMA user_version").fetchone()[0]
    if version not in _RENAMED_KINDS:
        raise InvalidInput(f"{path}: not a recording of schema version {sorted(_RENAMED_KINDS)} (found {version})")
    return _RENAMED_KINDS[version]


@contextlib.contextmanager
def transaction(db: sqlite3.Connection) -> Iterator[None]:
    """BEGIN IMMEDIATE … COMMIT; rolled back on any error, so a failed write leaves nothing of itself."""
    db.execute("BEGIN IMMEDIATE")
    try:
        yield
        db.execute("COMMIT")
    except BaseException:
        if db.in_transaction:
            with contextlib.suppress(sqlite3.Error):
                db.execute("ROLLBACK")
        raise


def recover(db: sqlite3.Connection) -> int:
    """Close every open episode as ``recovered`` at its last frame (at its start when it has none), and the
    recording likewise; returns how many episodes were closed. Only for a recording no writer holds."""
    with transaction(db):
        open_episodes = db.execute("SELECT idx, started FROM episodes WHERE closed IS NULL").fetchall()
        for idx, started in open_episodes:
            (last,) = db.execute("SELECT MAX(timestamp) FROM frames WHERE episode = ?", (idx,)).fetchone()
            closed = started if last is None else max(last, started)
            db.execute("UPDATE episodes SET closed = ?, closed_by = 'recovered' WHERE idx = ?", (closed, idx))
        (stopped,) = db.execute("SELECT stopped FROM recording").fetchone()
        if stopped is None:
            (last,) = db.execute(
                "SELECT MAX(x) FROM (SELECT MAX(closed) AS x FROM episodes UNION ALL SELECT created FROM recording)"
            ).fetchone()
            db.execute("UPDATE recording SET stopped = ?, stopped_by = 'recovered'", (last,))
    return len(open_episodes)


# ---- frames ↔ rows ---------------------------------------------------------------------------------------


def _blob(x: np.ndarray) -> bytes:
    return np.ascontiguousarray(x, dtype="<f8").tobytes()


def _array(blob: bytes, shape: tuple[int, ...]) -> np.ndarray:
    return np.frombuffer(blob, dtype="<f8").reshape(shape).astype(np.float64)  # a writable native copy


def frame_row(episode: int, seq: int, f: FrameRecord) -> tuple:
    h, s = f.human, f.solver
    if h is not None and h.kind not in INPUT_KINDS:
        raise InvalidInput(f"human.kind: {h.kind!r} is not one of {list(INPUT_KINDS)}")
    qpos = None if f.qpos is None else np.asarray(f.qpos, dtype=np.float64)
    if qpos is not None and qpos.ndim != 1:
        raise InvalidInput(f"qpos: one command (N,) per frame, got shape {qpos.shape}")
    human = None if h is None else np.asarray(h.values, dtype=np.float64)
    width, height = (None, None) if f.image_size is None else (int(f.image_size[0]), int(f.image_size[1]))
    return (
        episode, seq, float(f.timestamp), f.t, f.client_seq, f.image, width, height,
        None if h is None else h.kind, None if h is None else h.frame,
        None if human is None else json.dumps(list(human.shape)), None if human is None else _blob(human),
        None if qpos is None else _blob(qpos),
        None if s is None else int(bool(s.converged)), None if s is None else s.cost,
        None if s is None else int(s.iterations), None if s is None else float(s.ms),
        f.reason, None if f.check is None else json.dumps(f.check, allow_nan=False),
    )  # fmt: skip


def stored_frame(row: tuple, renamed: dict[str, InputKind]) -> StoredFrame:
    """``renamed``: ``check_schema``'s answer for the file the row comes from."""
    r = dict(zip(FRAME_COLUMNS, row, strict=True))
    human = None
    if r["human_kind"] is not None:
        values = _array(r["human"], tuple(json.loads(r["human_shape"])))
        kind = renamed[r["human_kind"]] if r["human_kind"] in renamed else r["human_kind"]
        human = HumanInput(kind=kind, values=values, frame=r["human_frame"])
    solver = None
    if r["converged"] is not None:
        solver = SolverStatus(converged=bool(r["converged"]), cost=r["cost"], iterations=r["iterations"],
                              ms=r["solve_ms"])  # fmt: skip
    qpos = None if r["qpos"] is None else _array(r["qpos"], (-1,))
    size = None if r["image_width"] is None else (r["image_width"], r["image_height"])
    return StoredFrame(
        episode=r["episode"], seq=r["seq"], timestamp=r["timestamp"], t=r["t"], client_seq=r["client_seq"],
        image=r["image"], image_size=size, human=human, qpos=qpos, solver=solver, reason=r["reason"],
        check=None if r["check_result"] is None else json.loads(r["check_result"]),
    )  # fmt: skip
