"""The tapping experiment and its simulated operator: the operator's own kinematics (``tip``, ``reach``), the
servo closing an error on a mapping that can follow it, and one short trial per mapping."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handretarget.experiments import mappings, tapping
from handretarget.experiments.exo_operator import REACH_RANGES, ExoOperator
from handretarget.human.exoskeleton.calibration import TRACKED
from handretarget.human.exoskeleton.finger import couple, forward
from handretarget.human.exoskeleton.simulated import RANGES
from handretarget.human.hand_model import FINGERS

MAPPINGS = list(tapping.MAPPINGS)


@pytest.fixture(scope="module")
def op() -> ExoOperator:
    return ExoOperator(3)


def test_tip_is_the_finger_fk_in_the_middle_base_and_near_what_the_exoskeleton_reconstructs() -> None:
    quiet = ExoOperator(3, noise_mm=0.0, noise_deg=0.0)
    theta = {d: couple(np.array([0.1, 0.5, 0.4, 0.0]), quiet.operator.lengths[d]) for d in TRACKED}
    state = quiet.state(theta)
    for d in TRACKED:
        T_W_tip = quiet.operator.T_W_B[d] @ forward(theta[d], quiet.operator.lengths[d])
        expected = (np.linalg.inv(quiet.operator.T_W_B["middle"]) @ T_W_tip)[:3, 3]
        np.testing.assert_allclose(quiet.tip(d, theta[d]), expected, atol=1e-12)
        # the reconstruction's {B3} is the calibrated one, off the true base by the arc fit's error only
        assert np.linalg.norm(state.T_aux_tips[0, FINGERS.index(d), :3, 3] - expected) < 0.003


@pytest.mark.parametrize("digit", TRACKED)
def test_reach_puts_the_fingertip_where_asked(op, digit) -> None:
    rng = np.random.default_rng(0)
    kappa = op.operator.lengths[digit].kappa
    for _ in range(5):
        goal = np.r_[[rng.uniform(lo, hi) for lo, hi in RANGES[digit]], 0.0]
        goal[3] = kappa * goal[2]
        theta = op.reach(digit, op.tip(digit, goal), np.zeros(4))
        assert np.linalg.norm(op.tip(digit, theta) - op.tip(digit, goal)) < 5e-5
        assert theta[3] == pytest.approx(kappa * theta[2])


def test_reach_stays_within_its_ranges_when_the_target_is_out_of_reach(op) -> None:
    theta = op.reach("index", np.array([0.5, 0.0, 0.0]), np.zeros(4))  # half a metre out: unreachable
    lo, hi = REACH_RANGES["index"].T
    assert ((theta[:3] >= lo - 1e-12) & (theta[:3] <= hi + 1e-12)).all()
    assert theta[1] == pytest.approx(lo[1], abs=0.05)  # the finger as straight as it goes, toward the target


def test_the_targets_are_three_on_a_line_and_one_off_it() -> None:
    p = tapping.robot().p_RW_targets
    line = (p[2] - p[0]) / np.linalg.norm(p[2] - p[0])
    off = [np.linalg.norm(np.cross(x - p[0], line)) for x in p]
    assert off[1] < 1e-4 and off[3] > 0.01
    assert np.linalg.norm(p[1] - p[0]) > 0.01


def test_the_servo_closes_an_error_the_cartesian_mapping_can_follow() -> None:
    """The nominal operator (no noise) servoing the robot thumb onto a point the Cartesian mapping puts it at
    for another thumb posture: their perceived mapping is the Cartesian one's, so the error closes."""
    quiet, r = ExoOperator(0, noise_mm=0.0, noise_deg=0.0), tapping.robot()
    mapper = mappings.load("cartesian", quiet)
    lengths = quiet.operator.lengths
    held = {d: couple(np.r_[tapping.HOLD, 0.0], lengths[d]) for d in ("index", "middle")}
    goal = couple(np.array([0.2, 0.5, 0.5, 0.0]), lengths["thumb"])
    target = r.thumb_tip(mapper.new_session().retarget(quiet.state({"thumb": goal, **held})).qpos)
    session = mapper.new_session()
    servo = quiet.servo("thumb", couple(np.r_[tapping.THUMB_START, 0.0], lengths["thumb"]), r.R_B3_RW, r.scale)
    errors = []
    for _ in range(100):  # 2 s
        e = r.thumb_tip(session.retarget(quiet.state({"thumb": servo.theta, **held})).qpos) - target
        errors.append(np.linalg.norm(e))
        servo.step(e)
    assert errors[0] > 0.02 and errors[-1] < tapping.TOLERANCE_M


@pytest.mark.parametrize("mapping", MAPPINGS)
def test_one_trial_per_mapping(mapping) -> None:
    tr = tapping.trajectory(1, mapping, time_limit_s=1.0)
    T = len(tr.time_s)
    assert tr.qpos.shape == (T, 16) and tr.error_m.shape == tr.k.shape == tr.target.shape == (T,)
    assert np.isfinite(tr.qpos).all() and np.isfinite(tr.error_m).all() and np.isfinite(tr.tap_error_m).all()
    assert ((tr.qpos >= tr.lower - 1e-9) & (tr.qpos <= tr.upper + 1e-9)).all()
    assert len(tr.tap_time_s) == len(tapping.TARGETS) and ((tr.tap_time_s > 0) & (tr.tap_time_s <= 1.0)).all()
    assert round(tr.tap_time_s.sum() * tapping.RATE_HZ) == T  # every frame belongs to one target's approach
    np.testing.assert_array_equal(np.unique(tr.target), np.arange(len(tapping.TARGETS)))
    if mapping.startswith("hybrid"):
        assert ((tr.k >= 0) & (tr.k <= 1)).all()
    else:
        assert np.isnan(tr.k).all()


def test_the_command_prints_a_row_per_mapping_and_writes_plots(capsys, tmp_path, monkeypatch) -> None:
    from handretarget.cli.main import main

    mappings = tuple(tapping.MAPPINGS)
    monkeypatch.setattr(tapping, "TIME_LIMIT_S", 0.2)
    assert main(["experiments", "tapping", "--trials", "1", "--json", "--plots", str(tmp_path)]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["mapping"] for r in rows] == list(mappings)
    assert all(len(r["error_mm"]) == 4 and 0 < r["time_s"] <= 0.2 and r["taps"] == 4 for r in rows)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"tapping_{m}{suffix}.png" for m in mappings for suffix in ("", "_q")
    )
