"""The handretarget command line, run in-process through ``main`` and once as a real process."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import torch

from handretarget import Retargeter
from handretarget.cli import demo_cmd, io, runs
from handretarget.cli.io import KeypointInput
from handretarget.cli.main import main
from handretarget.retarget.mappers import load_mapper

REPO_ROOT = Path(__file__).resolve().parents[2]
FIXTURE = REPO_ROOT / "fixtures" / "synthetic_sequences.npz"
N_FRAMES = 8  # open-hand frames: the solver converges on them in a few dozen iterations


@pytest.fixture(scope="module")
def keypoints() -> np.ndarray:
    return np.load(FIXTURE)["pinch"][:N_FRAMES]  # (T, 21, 3) wrist frame


@pytest.fixture(scope="module")
def retargeter() -> Retargeter:
    return Retargeter.load("allegro_right")


@pytest.fixture
def small_npz(tmp_path, keypoints) -> Path:
    path = tmp_path / "small.npz"
    np.savez(path, keypoints=keypoints)
    return path


def _retarget(capsys, *args) -> tuple[int, str]:
    code = main(["retarget", *map(str, args)])
    return code, capsys.readouterr().err


def test_retarget_npz_writes_the_documented_arrays(capsys, tmp_path, small_npz, retargeter):
    out = tmp_path / "deep" / "out.npz"
    code, err = _retarget(capsys, small_npz, "-o", out, "--frame", "wrist")
    assert code == 0
    with np.load(out, allow_pickle=False) as data:
        assert sorted(data.files) == ["converged", "cost", "iterations", "joint_names", "qpos"]
        assert data["qpos"].shape == (N_FRAMES, 16) and data["qpos"].dtype == np.float64
        assert list(data["joint_names"]) == retargeter.joint_names
        assert data["cost"].shape == data["iterations"].shape == (N_FRAMES,)
        assert data["converged"].dtype == bool and data["converged"].shape == (N_FRAMES,)
        assert (data["qpos"] >= retargeter.lower - 1e-9).all() and (data["qpos"] <= retargeter.upper + 1e-9).all()
        qpos = data["qpos"]
    assert f"{N_FRAMES} frames" in err and str(out) in err
    expected = retargeter.retarget_batch(np.load(small_npz)["keypoints"], frame="wrist").qpos
    np.testing.assert_allclose(qpos, expected, atol=1e-12)


def test_chunks_give_the_unchunked_answer(capsys, tmp_path, small_npz, retargeter, monkeypatch):
    monkeypatch.setattr(runs, "CHUNK", 3)  # 8 frames → chunks of 3, 3, 2, and a progress bar
    out = tmp_path / "out.npz"
    code, err = _retarget(capsys, small_npz, "-o", out, "--frame", "wrist")
    assert code == 0
    assert "retarget: 100%" in err
    expected = retargeter.retarget_batch(np.load(small_npz)["keypoints"], frame="wrist").qpos
    np.testing.assert_allclose(np.load(out)["qpos"], expected, atol=1e-9)


def test_stream_is_the_warm_started_session_from_a_reset(capsys, tmp_path, small_npz, retargeter):
    out = tmp_path / "out.npz"
    assert _retarget(capsys, small_npz, "-o", out, "--frame", "wrist", "--stream")[0] == 0
    retargeter.reset()
    expected = np.stack([retargeter.retarget(p, frame="wrist").qpos for p in np.load(small_npz)["keypoints"]])
    np.testing.assert_allclose(np.load(out)["qpos"], expected, atol=1e-12)


def test_trajectory_is_retarget_batch_trajectory(capsys, tmp_path, small_npz, retargeter):
    out = tmp_path / "out.npz"
    assert _retarget(capsys, small_npz, "-o", out, "--frame", "wrist", "--trajectory")[0] == 0
    expected = retargeter.retarget_batch(np.load(small_npz)["keypoints"], frame="wrist", trajectory=True).qpos
    np.testing.assert_allclose(np.load(out)["qpos"], expected, atol=1e-12)
    assert _retarget(capsys, small_npz, "-o", out, "--stream", "--trajectory")[0] == 2  # one mode at a time


def test_json_object_and_single_hand_list(capsys, tmp_path, keypoints):
    obj, single = tmp_path / "obj.json", tmp_path / "single.json"
    obj.write_text(json.dumps({"keypoints": keypoints[:2].tolist()}))
    single.write_text(json.dumps(keypoints[0].tolist()))
    assert _retarget(capsys, obj, "-o", tmp_path / "a.npz", "--frame", "wrist")[0] == 0
    assert _retarget(capsys, single, "-o", tmp_path / "b.npz", "--frame", "wrist")[0] == 0
    a, b = np.load(tmp_path / "a.npz")["qpos"], np.load(tmp_path / "b.npz")["qpos"]
    assert a.shape == (2, 16) and b.shape == (1, 16)
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)


def _bad_inputs(tmp_path: Path, keypoints: np.ndarray) -> dict[str, tuple[list[str], str]]:
    nan = keypoints.copy()
    nan[1, 8, 2] = np.nan
    np.savez(tmp_path / "nan.npz", keypoints=nan)
    np.savez(tmp_path / "shape.npz", keypoints=keypoints[:, :20])
    np.savez(tmp_path / "key.npz", kp=keypoints)
    (tmp_path / "key.json").write_text(json.dumps({"points": []}))
    (tmp_path / "garbage.json").write_text("{not json")
    (tmp_path / "garbage.npz").write_bytes(b"not a zip")
    (tmp_path / "hand.csv").write_text("0,0,0")
    np.savez(tmp_path / "good.npz", keypoints=keypoints[:1])
    good = str(tmp_path / "good.npz")
    return {
        "nan": ([str(tmp_path / "nan.npz")], "NaN or inf (first: frame 1, keypoint 8)"),
        "shape": ([str(tmp_path / "shape.npz")], "expected 21 keypoints per hand, got 20"),
        "npz key": ([str(tmp_path / "key.npz")], "no array 'keypoints' (arrays: ['kp'])"),
        "json key": ([str(tmp_path / "key.json")], "no key 'keypoints'"),
        "json": ([str(tmp_path / "garbage.json")], "not a readable JSON file"),
        "npz": ([str(tmp_path / "garbage.npz")], "not a readable .npz file"),
        "suffix": ([str(tmp_path / "hand.csv")], "expected a .npz or .json file"),
        "missing": ([str(tmp_path / "absent.npz")], "absent.npz: no such file"),
        "config": ([good, "--config", "nope"], "unknown robot config 'nope'"),
        "image size": ([good, "--landmarks", "image"], "image_size: required"),
    }


@pytest.mark.parametrize(
    "case", ["nan", "shape", "npz key", "json key", "json", "npz", "suffix", "missing", "config", "image size"]
)
def test_bad_input_exits_2_naming_the_problem(capsys, tmp_path, keypoints, case):
    args, message = _bad_inputs(tmp_path, keypoints)[case]
    code, err = _retarget(capsys, *args, "-o", tmp_path / "out.npz")
    assert code == 2
    assert err.startswith("handretarget: error: ") and message in err
    assert "Traceback" not in err
    assert not (tmp_path / "out.npz").exists()


def test_usage_error_exits_2(capsys, small_npz, tmp_path):
    code, err = _retarget(capsys, small_npz, "-o", tmp_path / "out.npz", "--frame", "camera")
    assert code == 2 and "invalid choice: 'camera'" in err


def test_subprocess_retarget_and_error(tmp_path, small_npz):
    out = tmp_path / "out.npz"
    cmd = [sys.executable, "-m", "handretarget.cli.main", "retarget"]
    ok = subprocess.run([*cmd, str(small_npz), "-o", str(out)], cwd=REPO_ROOT, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert np.load(out)["qpos"].shape == (N_FRAMES, 16)
    bad = subprocess.run(
        [*cmd, str(tmp_path / "absent.json"), "-o", str(out)], cwd=REPO_ROOT, capture_output=True, text=True
    )
    assert bad.returncode == 2
    assert bad.stderr.strip() == f"handretarget: error: {tmp_path / 'absent.json'}: no such file"


def test_bench_prints_one_json_object(capsys, small_npz):
    threads = torch.get_num_threads()
    try:
        code = main(["bench", "--input", str(small_npz), "--frame", "wrist", "--threads", "1"])
    finally:
        torch.set_num_threads(threads)
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["input"] == {
        "source": f"file {small_npz}",
        "frames": N_FRAMES,
        "frame": "wrist",
        "landmarks": "world",
    }
    assert report["torch_threads"] == 1
    stream, batch = report["stream"], report["batch"]
    assert 0 < stream["p50_ms"] <= stream["p99_ms"]
    assert batch["frames_per_s"] > 0 and batch["runs"] == 3
    for path in (stream, batch):
        assert 0.0 <= path["converged_share"] <= 1.0
        assert path["quality"]["frames"] == N_FRAMES
        assert path["quality"]["limit_violations"] == 0
        assert set(path["quality"]) == {
            "frames",
            "wrist_tip_error_mm",
            "thumb_finger_error_mm",
            "pinch_preserved",
            "jitter",
            "limit_violations",
            "motion_lag_frames",
        }


def test_demo_summarises_and_writes(capsys, tmp_path, keypoints, monkeypatch):
    monkeypatch.setattr(demo_cmd, "default_input", lambda: KeypointInput(keypoints[:4], "wrist", "test hand"))
    threads = torch.get_num_threads()
    try:
        code = main(["demo", "-o", str(tmp_path / "demo.npz")])
    finally:
        torch.set_num_threads(threads)
    assert code == 0
    out = capsys.readouterr().out
    for label in (
        "frames",
        "per-frame p50",
        "converged",
        "wrist→tip error",
        "pinch preserved",
        "jitter",
        "limit violations",
    ):
        assert label in out
    assert "test hand" in out and "  frames            4\n" in out
    assert np.load(tmp_path / "demo.npz")["qpos"].shape == (4, 16)


def test_demo_without_output_writes_into_a_new_temporary_directory_it_prints(capsys, tmp_path, keypoints,
                                                                               monkeypatch):  # fmt: skip
    monkeypatch.setattr(demo_cmd, "default_input", lambda: KeypointInput(keypoints[:4], "wrist", "test hand"))
    work, temp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    temp.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    threads = torch.get_num_threads()
    written = []
    try:
        for _ in range(2):
            assert main(["demo"]) == 0
            (line,) = [w for w in capsys.readouterr().out.splitlines() if w.strip().startswith("wrote")]
            written.append(Path(line.split(maxsplit=1)[1]))
    finally:
        torch.set_num_threads(threads)
    assert list(work.iterdir()) == []  # nothing in the working directory
    assert [p.name for p in written] == ["demo_qpos.npz"] * 2 and written[0].parent != written[1].parent
    assert all(p.parent.parent == temp and p.parent.name.startswith("handretarget-demo-") for p in written)
    assert np.load(written[0])["qpos"].shape == (4, 16)


def test_bench_takes_any_mapper_and_says_it_cannot_score_one_without_target_vectors(capsys, small_npz):
    """The five-to-three mapper streams and batches like any; quality needs the vector mapper's target vectors."""
    threads = torch.get_num_threads()
    try:
        code = main(["bench", "--config", "three_finger", "--input", str(small_npz), "--frame", "wrist",
                     "--threads", "1"])  # fmt: skip
    finally:
        torch.set_num_threads(threads)
    assert code == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert report["config"] == "three_finger"
    for path in ("stream", "batch", "batch_sequence"):
        assert report[path]["quality"] is None
        assert 0.0 <= report[path]["converged_share"] <= 1.0
    assert report["batch"]["mean_iterations"] == 0.0  # closed form
    assert report["stream"]["sim"]["frames"] == N_FRAMES
    assert "three_finger is a five_to_three config" in captured.err and "quality is null" in captured.err


def test_demo_streams_a_joint_mapper_and_says_why_there_is_no_quality(capsys, tmp_path, keypoints, monkeypatch):
    monkeypatch.setattr(demo_cmd, "default_input", lambda: KeypointInput(keypoints[:4], "wrist", "test hand"))
    threads = torch.get_num_threads()
    try:
        code = main(["demo", "--config", "allegro_right_joint", "-o", str(tmp_path / "demo.npz")])
    finally:
        torch.set_num_threads(threads)
    assert code == 0
    out = capsys.readouterr().out
    assert "handretarget demo: allegro_right_joint, test hand" in out and "  frames            4\n" in out
    assert "  quality           n/a: scored against target vectors, which the joint mapper has none of\n" in out
    assert "wrist→tip error" not in out
    written = np.load(tmp_path / "demo.npz")["qpos"]
    m = load_mapper("allegro_right_joint")
    limiter, batch = m.limiter(), m.retarget_batch(keypoints[:4], frame="wrist").qpos
    expected = [limiter(q, (k + 1) / 30) for k, q in enumerate(batch)]  # a frame at 30 Hz apart
    np.testing.assert_array_equal(written, expected)  # closed form: the stream is the batch, limited


def test_default_input_falls_back_to_the_generated_sequences(tmp_path, monkeypatch):
    monkeypatch.setattr(io, "RECORDING", tmp_path / "absent.npz")  # as on a clone without shared/
    inp = io.default_input()
    arrays = np.load(FIXTURE)
    np.testing.assert_array_equal(inp.keypoints, np.concatenate([arrays[k] for k in io.SYNTHETIC_KEYS]))
    assert inp.frame == "wrist" and inp.description.startswith("synthetic")


def test_retarget_reports_steps_above_the_velocity_limits_and_limit_applies_them(capsys, tmp_path, shared_trajectory):
    from handretarget.retarget.limiter import limit_path, steps_over

    src, raw, limited = tmp_path / "in.npz", tmp_path / "raw.npz", tmp_path / "limited.npz"
    np.savez(src, keypoints=shared_trajectory[:90])
    code, err = _retarget(capsys, src, "-o", raw, "--frame", "wrist")
    over = int(err.split(" of 89 steps above the velocity limits at 30 fps")[0].rsplit(" ", 1)[1])
    m = load_mapper("allegro_right")
    t, q = np.arange(90) / 30, np.load(raw)["qpos"]
    assert code == 0 and over == int(steps_over(q, t, m.velocity_limits[0]).sum()) > 0
    code, err = _retarget(capsys, src, "-o", limited, "--frame", "wrist", "--limit", "--fps", "60")
    assert code == 0 and " 0 of 89 steps above the velocity limits at 60 fps" in err
    np.testing.assert_array_equal(np.load(limited)["qpos"], limit_path(m.limiter(), q, np.arange(90) / 60))
    assert _retarget(capsys, src, "-o", limited, "--fps", "-1")[0] == 2
