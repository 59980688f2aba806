"""Several recordings exported as one dataset: episodes numbered across them, each image and provenance entry
from its own recording; recordings of two configs refused."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pyarrow.parquet as pq
import pytest

from handretarget.errors import InvalidInput
from handretarget.export import export_recordings
from handretarget.record import RecordingMeta, RecordingStore, config_json
from tests.export.recording import JOINTS, LENGTHS, TASKS, commanded, decode, make_recording


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    store = RecordingStore(tmp_path_factory.mktemp("several"))
    return store, [make_recording(store, seed=1), make_recording(store, seed=2)]


def test_lerobot_numbers_the_episodes_across_the_recordings(two, tmp_path):
    store, recs = two
    summary = export_recordings([(store, r.id) for r in recs], "lerobot", tmp_path / "ds")
    per_episode = [len(commanded(r.frames[i])) for r in recs for i in range(len(TASKS))]
    assert (summary["episodes"], summary["frames"]) == (4, sum(per_episode))
    assert summary["recordings"] == [r.id for r in recs]
    data = pq.read_table(tmp_path / "ds" / "data" / "chunk-000" / "file-000.parquet")
    episode = data.column("episode_index").to_numpy()
    assert np.bincount(episode).tolist() == per_episode
    action = np.stack(data.column("action").to_numpy(zero_copy_only=False))
    want = np.concatenate([[f.qpos for f in commanded(r.frames[i])] for r in recs for i in range(len(TASKS))])
    np.testing.assert_allclose(action, want.astype(np.float32))  # the second recording's commands, not the first's
    body = json.loads((tmp_path / "ds" / "meta" / "handretarget.json").read_text())
    assert body["recording"] is None
    assert [(e["recording"], e["recording_episode"]) for e in body["episodes"]] == [
        (r.id, i) for r in recs for i in range(len(TASKS))
    ]


def test_hdf5_takes_each_episode_from_its_own_recording(two, tmp_path):
    store, recs = two
    export_recordings([(store, recs[1].id), (store, recs[0].id)], "hdf5", tmp_path / "h5")
    for n, (rec, episode) in enumerate([(recs[1], 0), (recs[1], 1), (recs[0], 0), (recs[0], 1)]):
        frames = commanded(rec.frames[episode])
        with h5py.File(tmp_path / "h5" / f"episode_{n}.hdf5") as f:
            assert (f.attrs["recording"], f.attrs["recording_episode"]) == (rec.id, episode)
            np.testing.assert_array_equal(f["action"][:], np.stack([fr.qpos for fr in frames]))
            np.testing.assert_array_equal(f["observations/images/camera"][-1], decode(frames[-1].image))
    assert len(list((tmp_path / "h5").glob("episode_*.hdf5"))) == 2 * len(LENGTHS)


def test_recordings_of_two_configs_are_refused(two, tmp_path):
    store, recs = two
    other = store.create(RecordingMeta(robot="leap_right", joint_names=JOINTS, config=config_json({"name": "x"})))
    other.begin_episode("t")
    other.close()
    with pytest.raises(InvalidInput, match="one dataset takes one robot and config"):
        export_recordings([(store, recs[0].id), (store, other.id)], "lerobot", tmp_path / "no")
    assert not (tmp_path / "no").exists()
