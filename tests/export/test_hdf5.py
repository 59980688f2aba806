"""``handretarget export --format hdf5``: ACT-style files read back with h5py, every frame against the
recording, bit for bit."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.export.recording import JOINTS, LENGTHS, TASKS, commanded, decode, run_cli


@pytest.fixture(scope="module")
def exported(recorded, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "hdf5"
    code, stdout, err = run_cli("export", "--store", recorded.store.root, "--id", recorded.id, "--format", "hdf5",
                                "-o", out)  # fmt: skip
    assert code == 0, err
    assert json.loads(stdout)["frames"] == sum(LENGTHS) - 2
    return out


def test_one_file_per_episode_and_the_provenance(exported, recorded):
    assert sorted(p.name for p in exported.iterdir()) == ["episode_0.hdf5", "episode_1.hdf5", "handretarget.json"]
    body = json.loads((exported / "handretarget.json").read_text())
    assert (body["recording"], body["joint_names"], body["fps"]) == (recorded.id, JOINTS, 10)
    assert [e["recording_seq"] for e in body["episodes"]] == [[0, 1, 3, 4, 5, 6], [0, 1, 3, 4]]


def test_every_frame_comes_back_bit_for_bit(exported, recorded):
    for episode, frames in recorded.frames.items():
        kept = commanded(frames)
        with h5py.File(exported / f"episode_{episode}.hdf5", "r") as f:
            assert f.attrs["task"] == TASKS[episode] and list(f.attrs["joint_names"]) == JOINTS
            assert (f.attrs["fps"], f.attrs["sim"], f.attrs["recording"]) == (10, False, recorded.id)
            assert f.attrs["recording_episode"] == episode and f.attrs["robot"] == "allegro_right"
            assert len(f.attrs["config_hash"]) == 64
            action, qpos = f["action"][()], f["observations/qpos"][()]
            assert action.dtype == np.float64 and action.shape == (len(kept), 16)
            assert action.tobytes() == np.stack([x.qpos for x in kept]).tobytes()
            assert qpos.tobytes() == np.stack([kept[max(i - 1, 0)].qpos for i in range(len(kept))]).tobytes()
            human = f["observations/human/keypoints"][()]
            assert human.tobytes() == np.stack([x.human.values for x in kept]).tobytes()
            assert f["timestamp"][()].tolist() == [x.timestamp for x in kept]
            images = f["observations/images/camera"]
            assert images.dtype == np.uint8 and images.shape == (len(kept), 48, 64, 3)
            for i, x in enumerate(kept):  # decoded exactly as the JPEG decodes
                assert np.array_equal(images[i], decode(x.image))
