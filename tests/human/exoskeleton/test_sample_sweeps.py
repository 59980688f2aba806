"""The shipped calibration motion (fixtures/calibration_sweeps.npz): it calibrates to the simulated operator who
made it, ``handretarget calibrate`` takes it as docs/exoskeleton.md shows, and its generator rebuilds it."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from tests.cli.running import run_main

FIXTURES = Path(__file__).resolve().parents[3] / "fixtures"
SWEEPS = FIXTURES / "calibration_sweeps.npz"
# The fit's errors against the operator's true hand, bounded well above what 0.5 mm of noise per axis over a
# 90° sweep gives (at most 0.7 mm, 0.6 mm, 0.4° on this file) and well below what a wrong fit gives.
BASE_M, LENGTH_M, AXIS_DEG, RESIDUAL_M = 0.002, 0.0015, 1.0, 0.001


def _generator():
    spec = importlib.util.spec_from_file_location("make_calibration_sweeps", FIXTURES / "make_calibration_sweeps.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def sweeps() -> dict[str, np.ndarray]:
    with np.load(SWEEPS) as data:
        return dict(data)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


def test_the_sweeps_calibrate_to_the_operator_who_made_them(sweeps) -> None:
    cal = calibrate(sweeps, operator="ada")
    truth = SimulatedOperator(_generator().SEED)  # the same seed: the same hand and mounting
    for d in TRACKED:
        f = cal.fingers[d]
        assert f.warnings == (), d
        assert np.linalg.norm(f.T_W_B[:3, 3] - truth.T_W_B[d][:3, 3]) < BASE_M, d
        assert abs(f.lengths.total - truth.lengths[d].total) < LENGTH_M, d
        assert _angle_deg(f.T_W_B[:3, 1], truth.T_W_B[d][:3, 1]) < AXIS_DEG, d  # the flexion axis
        assert _angle_deg(f.T_W_B[:3, 0], truth.T_W_B[d][:3, 0]) < AXIS_DEG, d  # straight out
        assert f.fit.residual_rms < RESIDUAL_M and 85.0 < f.fit.span_deg < 95.0, d


def test_calibrate_on_the_command_line_prints_and_writes_that_calibration(sweeps, tmp_path) -> None:
    code, out, err = run_main("calibrate", SWEEPS, "-o", tmp_path / "CAL.json", "--operator", "ada")
    assert code == 0 and "warning" not in err
    expected = calibrate(sweeps, operator="ada").to_json()
    assert json.loads(out) == expected == json.loads((tmp_path / "CAL.json").read_text())


def test_the_generator_rebuilds_the_shipped_file_value_for_value(sweeps) -> None:
    """Values, not bytes: the bytes also depend on numpy's zip writer, which a numpy release may change."""
    fresh = _generator().build_sweeps()
    assert sorted(sweeps) == sorted(fresh) == sorted(TRACKED)
    for d in TRACKED:
        assert sweeps[d].shape == (100, 3) and sweeps[d].dtype == np.float64
        np.testing.assert_allclose(sweeps[d], fresh[d], rtol=0.0, atol=1e-12, err_msg=d)
