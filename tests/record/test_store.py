"""The recording store: every field back bit for bit, episodes opened and closed, failed writes leaving
nothing behind, and what a dead writer left open closed as recovered at its last frame."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from handretarget.errors import InvalidInput, StorageError, UnknownRecording
from handretarget.record import FrameRecord, RecordingStore, StoredFrame, resolve_under
from handretarget.record.database import DB_NAME, DDL, FRAME_COLUMNS

REPO_ROOT = Path(__file__).resolve().parents[2]


def assert_same_array(got: np.ndarray, want) -> None:
    want = np.asarray(want, dtype=np.float64)
    assert got.dtype == np.float64 and got.shape == want.shape and got.tobytes() == want.tobytes()


def assert_same_frame(got: StoredFrame, want: FrameRecord) -> None:
    for f in dataclasses.fields(FrameRecord):
        g, w = getattr(got, f.name), getattr(want, f.name)
        if f.name == "qpos":
            assert (g is None) == (w is None)
            if w is not None:
                assert_same_array(g, w)
        elif f.name == "human":
            assert (g is None) == (w is None)
            if w is not None:
                assert (g.kind, g.frame) == (w.kind, w.frame)
                assert_same_array(g.values, w.values)
        elif f.name == "image_size":
            assert g == (None if w is None else tuple(w))
        else:
            assert g == w and type(g) is type(w), f.name


def test_every_field_comes_back_bit_for_bit(store, meta, frames):
    start = time.time()
    w = store.create(meta)
    assert w.begin_episode("pick up the red cube") == 0
    assert w.append(frames[:2]) + w.append(frames[2:]) == list(range(len(frames)))
    w.close()
    with store.reader(w.id) as rec:
        info, got = rec.info(), list(rec.frames(0))
    assert [(f.episode, f.seq) for f in got] == [(0, i) for i in range(len(frames))]
    for g, want in zip(got, frames, strict=True):
        assert_same_frame(g, want)
    assert (info.id, info.robot, info.joint_names, info.operator, info.calibration, info.source, info.config) == (
        w.id, meta.robot, meta.joint_names, meta.operator, meta.calibration, meta.source, meta.config)  # fmt: skip
    assert info.config_hash == hashlib.sha256(meta.config.encode()).hexdigest()
    (ep,) = info.episodes
    assert (ep.index, ep.task, ep.closed_by, ep.frames) == (0, "pick up the red cube", "stop", len(frames))
    assert start <= info.created <= ep.started <= ep.closed <= info.stopped <= time.time()
    assert info.stopped_by == "stop" and info.frames == len(frames)


def test_arrays_are_the_frames_as_columns(store, meta, frames):
    w = store.create(meta)
    w.begin_episode("a")
    w.append(frames)
    with store.reader(w.id) as rec:
        a, images = rec.arrays(0), list(rec.images(0))
    T = len(frames)
    assert a.seq.tolist() == list(range(T)) and a.qpos.shape == (T, 16)
    assert a.commanded.tolist() == [f.qpos is not None for f in frames]
    assert np.isnan(a.qpos[1]).all() and a.reason[1] == "no hand detected"
    for i in np.flatnonzero(a.commanded):
        assert a.qpos[i].tobytes() == frames[i].qpos.tobytes()
    assert a.has_image.tolist() == [True, True, False, False, False, False]
    assert images == [(0, frames[0].image), (1, frames[1].image)]
    assert a.human_kind.tolist() == ["keypoints", "", "keypoints", "keypoints", "joint_angles", "exo_poses"]
    assert a.human["keypoints"].shape == (T, 21, 3) and a.human["exo_poses"].shape == (T, 3, 4, 4)
    assert np.isnan(a.human["keypoints"][[1, 4, 5]]).all()
    assert a.human["keypoints"][2].tobytes() == frames[2].human.values.tobytes()
    assert a.human["joint_angles"][4].tobytes() == frames[4].human.values.tobytes()
    assert np.isnan(a.t[[2, 4]]).all() and a.t[0] == 0.5 and a.client_seq[0] == 7 and np.isnan(a.client_seq[3])
    assert np.isnan(a.cost[[1, 3]]).all() and a.iterations[1] == 0 and not a.converged[1]
    assert a.solve_ms[3] == 0.25


def test_a_new_episode_closes_the_open_one_and_numbers_its_own_frames(store, meta, frames):
    w = store.create(meta)
    w.begin_episode("a")
    w.append(frames[:2])
    assert w.begin_episode("b") == 1
    assert w.append(frames[2:3]) == [0]
    assert w.end_episode() == 1 and w.end_episode() is None
    with pytest.raises(InvalidInput, match="no open episode"):
        w.append(frames[:1])
    assert w.begin_episode("c") == 2
    w.close()
    with pytest.raises(InvalidInput, match="stopped"):
        w.append(frames[:1])
    with store.reader(w.id) as rec:
        episodes = rec.info().episodes
        assert [f.seq for f in rec.frames(1)] == [0]
        with pytest.raises(UnknownRecording, match="no episode 7"):
            list(rec.frames(7))
    assert [(e.index, e.task, e.closed_by, e.frames) for e in episodes] == [
        (0, "a", "stop", 2), (1, "b", "stop", 1), (2, "c", "stop", 0)]  # fmt: skip
    assert episodes[0].closed == episodes[1].started


def test_a_dead_writers_open_episode_is_closed_as_recovered_at_its_last_frame(store, meta, frames):
    w = store.create(meta)
    w.begin_episode("a")
    now = time.time()
    frames = [dataclasses.replace(f, timestamp=now + i) for i, f in enumerate(frames)]
    w.append(frames)
    with store.reader(w.id) as rec:  # while the writer lives its episode stays open, whoever reads
        assert rec.info().episodes[0].closed is None
    assert store.recover(w.id) == 0
    w.abandon()  # the lock goes, nothing more is written: what a killed process leaves
    assert store.recover(w.id) == 1 and store.recover(w.id) == 0
    with store.reader(w.id) as rec:
        info = rec.info()
        assert rec.episodes(closed_only=True) == info.episodes
    (ep,) = info.episodes
    assert (ep.closed_by, ep.closed, ep.frames) == ("recovered", frames[-1].timestamp, len(frames))
    assert (info.stopped_by, info.stopped) == ("recovered", frames[-1].timestamp)


def test_an_empty_open_episode_is_recovered_at_its_start(store, meta):
    w = store.create(meta)
    w.begin_episode("a")
    w.abandon()
    (ep,) = store.info(w.id).episodes
    assert ep.closed_by == "recovered" and ep.closed == ep.started and ep.frames == 0


WRITER = """
import sys, time
import numpy as np
from handretarget.record import FrameRecord, RecordingMeta, RecordingStore
w = RecordingStore(sys.argv[1]).create(RecordingMeta(robot="r", joint_names=["a"], config="{}"))
w.begin_episode("until killed")
print(w.id, flush=True)
i = 0
while True:
    (seq,) = w.append([FrameRecord(timestamp=time.time(), client_seq=i, qpos=np.array([i * 0.5]))])
    print(seq, flush=True)  # after the commit: what a client would have been answered
    i += 1
"""


def test_a_writer_killed_mid_episode_loses_no_committed_frame(tmp_path):
    root = tmp_path / "recordings"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(root)], cwd=REPO_ROOT, stdout=subprocess.PIPE,
                            text=True)  # fmt: skip
    try:
        recording_id = proc.stdout.readline().strip()
        acked = [int(proc.stdout.readline()) for _ in range(100)]
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL and acked == list(range(100))
    with RecordingStore(root).reader(recording_id) as rec:
        got, (ep,) = list(rec.frames(0)), rec.info().episodes
    assert [f.seq for f in got] == list(range(len(got))) and len(got) >= len(acked)
    assert [f.client_seq for f in got] == [f.seq for f in got]
    assert all(f.qpos.tolist() == [f.seq * 0.5] for f in got)
    assert ep.closed_by == "recovered" and ep.closed == got[-1].timestamp


def test_a_full_disk_fails_the_write_and_keeps_every_frame_before_it(store, meta, frames, full_disk):
    w = store.create(meta)
    w.begin_episode("a")
    full_disk(w)
    written = []
    with pytest.raises(StorageError, match="database or disk is full"):
        for _ in range(10_000):
            written += w.append([frames[2]])  # keypoints, under 1 kB: a few fit in the room left
    with pytest.raises(StorageError, match="database or disk is full"):
        w.append(frames)  # a batch is all or nothing
    w.abandon()
    with store.reader(w.id) as rec:
        assert [f.seq for f in rec.frames(0)] == written
    assert 0 < len(written) < 10_000


def test_a_root_that_cannot_be_made_is_a_storage_error(tmp_path, meta):
    (tmp_path / "file").write_text("not a directory")
    with pytest.raises(StorageError, match="cannot create"):
        RecordingStore(tmp_path / "file" / "recordings").create(meta)


def test_a_read_only_directory_is_a_storage_error_and_keeps_nothing(tmp_path, meta):
    root = tmp_path / "read-only"
    root.mkdir()
    root.chmod(0o555)
    try:
        if os.access(root, os.W_OK):
            pytest.skip("this user writes into read-only directories (root); the file-as-parent test stands in")
        with pytest.raises(StorageError, match="Permission denied"):
            RecordingStore(root).create(meta)
        assert list(root.iterdir()) == []
    finally:
        root.chmod(0o755)


@pytest.mark.parametrize("bad", [
    "../" + "0" * 29, "/etc/passwd", "0" * 31, "0" * 33, "A" * 32, "", "..", "0" * 31 + "/", "0" * 31 + "\x00",
])  # fmt: skip
def test_ids_other_than_generated_ones_are_refused(store, bad):
    for use in (store.reader, store.delete, store.recover):
        with pytest.raises(InvalidInput, match="not a recording id"):
            use(bad)


def test_paths_are_resolved_under_the_root(tmp_path):
    for part in ("..", "../x", "/etc", "a/b", "", "."):
        with pytest.raises(InvalidInput):
            resolve_under(tmp_path, part)
    assert resolve_under(tmp_path, "a", "b") == tmp_path.resolve() / "a" / "b"


def test_a_symlink_out_of_the_root_is_refused_and_never_followed(store, meta, tmp_path):
    outside = RecordingStore(tmp_path / "outside")
    w = outside.create(meta)
    w.close()
    store.root.mkdir(parents=True)
    (store.root / w.id).symlink_to(outside.root / w.id)
    for use in (store.reader, store.delete, store.recover):
        with pytest.raises(InvalidInput, match="symlink"):
            use(w.id)
    linked = "f" * 32  # a real directory whose database is a link to another recording's
    (store.root / linked).mkdir()
    (store.root / linked / DB_NAME).symlink_to(outside.root / w.id / DB_NAME)
    with pytest.raises(InvalidInput, match="symlink"):
        store.reader(linked)
    assert store.list() == []
    assert outside.info(w.id).frames == 0  # the target is untouched


def test_a_recording_a_writer_holds_is_not_deleted(store, meta):
    w = store.create(meta)
    with pytest.raises(StorageError, match="stop it first"):
        store.delete(w.id)
    w.close()
    store.delete(w.id)
    assert store.ids() == []
    with pytest.raises(UnknownRecording):
        store.reader(w.id)


def test_a_database_that_is_not_a_recording_is_refused(store):
    directory = store.root / ("e" * 32)
    directory.mkdir(parents=True)
    sqlite3.connect(directory / DB_NAME).execute("CREATE TABLE x (y)").connection.close()
    with pytest.raises(InvalidInput, match="schema version"):
        store.reader("e" * 32)


def test_a_version_1_recording_reads_its_exoskeleton_poses_under_their_own_name(store, meta, frames):
    """Version 1 named exoskeleton poses fingertip_poses (the {B3} part's name); such a file still reads, as is."""
    w = store.create(meta)
    w.begin_episode("a")
    w.append(frames)
    w.close()
    path = store.root / w.id / DB_NAME
    old = path.with_name("v1.sqlite")
    v1_ddl = DDL.replace("'exo_poses'", "'fingertip_poses'").replace("user_version = 2", "user_version = 1")
    assert v1_ddl != DDL and "user_version = 1" in v1_ddl
    db = sqlite3.connect(old)
    db.executescript(v1_ddl)
    db.execute("ATTACH ? AS new", (str(path),))
    for table in ("recording", "episodes"):
        db.execute(f"INSERT INTO {table} SELECT * FROM new.{table}")
    old_kind = "REPLACE(human_kind, 'exo_poses', 'fingertip_poses')"
    columns = ", ".join(old_kind if c == "human_kind" else c for c in FRAME_COLUMNS)
    db.execute(f"INSERT INTO frames ({', '.join(FRAME_COLUMNS)}) SELECT {columns} FROM new.frames")
    assert db.execute("SELECT COUNT(*) FROM frames WHERE human_kind = 'fingertip_poses'").fetchone() == (1,)
    db.commit()
    db.execute("DETACH new")
    db.close()
    for p in path.parent.glob(DB_NAME + "*"):
        p.unlink()
    old.rename(path)
    with store.reader(w.id) as rec:
        stored = list(rec.frames(0))
        kinds = rec.arrays(0).human_kind.tolist()
    assert kinds == ["keypoints", "", "keypoints", "keypoints", "joint_angles", "exo_poses"]
    h = stored[5].human
    assert h is not None and (h.kind, h.frame) == ("exo_poses", frames[5].human.frame)
    assert h.values.tobytes() == frames[5].human.values.tobytes()
