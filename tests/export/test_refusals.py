"""What an export refuses, with a message naming why: an open episode, an unknown recording or episode, an id
that is not one (no path is built from it), an output directory that is not new or empty."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handretarget.errors import InvalidInput, UnknownRecording
from handretarget.export import export_recording
from handretarget.record import FrameRecord, RecordingMeta, RecordingStore
from tests.export.recording import JOINTS, make_recording, run_cli


def test_an_open_episode_is_refused_and_left_out(tmp_path):
    store = RecordingStore(tmp_path / "recordings")
    writer = store.create(RecordingMeta(robot="allegro_right", joint_names=JOINTS, config="{}"))
    writer.begin_episode("closed")
    writer.append([FrameRecord(timestamp=1.0, qpos=_q())])
    writer.begin_episode("still recording")  # closes the first, opens this one
    writer.append([FrameRecord(timestamp=1.1, qpos=_q())])
    try:
        with pytest.raises(InvalidInput, match="episode 1 is still recording"):
            export_recording(store, writer.id, "lerobot", tmp_path / "a", episodes=[1])
        assert not (tmp_path / "a").exists()
        summary = export_recording(store, writer.id, "hdf5", tmp_path / "b")  # the closed one only
        assert summary["episodes"] == [0] and summary["frames"] == 1
        assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["episode_0.hdf5", "handretarget.json"]
        writer.end_episode()
        writer.begin_episode("empty and open")
        with pytest.raises(InvalidInput, match="no closed episode|still recording"):
            export_recording(store, writer.id, "hdf5", tmp_path / "c", episodes=[2])
    finally:
        writer.close()


def test_unknown_recordings_and_episodes(tmp_path):
    store = RecordingStore(tmp_path / "recordings")
    rec = make_recording(store)
    with pytest.raises(UnknownRecording, match="no stored recording"):
        export_recording(store, "0" * 32, "lerobot", tmp_path / "a")
    with pytest.raises(InvalidInput, match=r"no episode 7; it has \[0, 1\]"):
        export_recording(store, rec.id, "lerobot", tmp_path / "a", episodes=[7])
    with pytest.raises(InvalidInput, match="format 'csv' is not one of"):
        export_recording(store, rec.id, "csv", tmp_path / "a")
    assert not (tmp_path / "a").exists()
    code, _, err = run_cli("export", tmp_path / "recordings" / ("f" * 32), "--format", "hdf5", "-o", tmp_path / "a")
    assert code == 2 and "no stored recording" in err


@pytest.mark.parametrize("bad", ["..", "../recordings", "/etc", "a" * 31, "A" * 32, "", "."])
def test_an_id_that_is_not_one_builds_no_path(tmp_path, bad):
    store = RecordingStore(tmp_path / "recordings")
    make_recording(store)
    with pytest.raises(InvalidInput, match="not a recording id"):
        export_recording(store, bad, "lerobot", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_a_recording_path_with_dot_dot_names_no_recording(tmp_path):
    store = RecordingStore(tmp_path / "recordings")
    rec = make_recording(store)
    code, _, err = run_cli("export", rec.directory / "..", "--format", "hdf5", "-o", tmp_path / "out")
    assert code == 2 and "is not a recording id" in err and not (tmp_path / "out").exists()
    code, _, err = run_cli("export", rec.directory, "--store", store.root, "--format", "hdf5", "-o", tmp_path / "o")
    assert code == 2 and "not both" in err


def test_an_output_that_exists_and_is_not_empty_is_left_alone(tmp_path):
    store = RecordingStore(tmp_path / "recordings")
    rec = make_recording(store)
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    code, _, err = run_cli("export", rec.directory, "--format", "lerobot", "-o", out)
    assert code == 2 and "exists and is not empty" in err
    assert [p.name for p in out.iterdir()] == ["mine.txt"] and (out / "mine.txt").read_text() == "keep me"
    (tmp_path / "file").write_text("x")
    with pytest.raises(InvalidInput, match="not a directory"):
        export_recording(store, rec.id, "hdf5", tmp_path / "file")
    empty = tmp_path / "empty"
    empty.mkdir()
    summary = export_recording(store, rec.id, "hdf5", empty)  # an empty directory is fine
    assert summary["episodes"] == [0, 1] and (empty / "episode_1.hdf5").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "file", "out", "recordings"]  # nothing staged


def test_a_failed_export_leaves_nothing(tmp_path, monkeypatch):
    store = RecordingStore(tmp_path / "recordings")
    rec = make_recording(store)

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("handretarget.export.lerobot._write_tasks", broken)
    with pytest.raises(OSError, match="disk full"):
        export_recording(store, rec.id, "lerobot", tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["recordings"]


def test_the_summary_is_json_on_stdout(tmp_path):
    rec = make_recording(RecordingStore(tmp_path / "recordings"))
    code, out, err = run_cli("export", rec.directory, "--format", "hdf5", "-o", tmp_path / "x", "--episode", "1",
                             "--fps", "25")  # fmt: skip
    assert code == 0, err
    assert json.loads(out) == {"format": "hdf5", "output": str(tmp_path / "x"), "recording": rec.id,
                               "episodes": [1], "frames": 4, "fps": 25}  # fmt: skip


def _q() -> np.ndarray:
    return np.arange(len(JOINTS), dtype=np.float64)


@pytest.mark.parametrize("camera", ["../up", "a/b", "", "."])
def test_a_camera_name_is_a_plain_word(tmp_path, camera):
    rec = make_recording(RecordingStore(tmp_path / "recordings"))
    with pytest.raises(InvalidInput, match="camera name"):
        export_recording(rec.store, rec.id, "lerobot", tmp_path / "out", camera=camera)
    assert not (tmp_path / "out").exists()
