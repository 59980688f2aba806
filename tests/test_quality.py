"""quality_metrics on cases whose answers are known by construction."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from handretarget import InvalidInput, Retargeter
from handretarget.quality import lag_frames, quality_metrics
from handretarget.retarget.filters import FilterParams, JointFilter

ERROR_MM = 5.0


@pytest.fixture(scope="module")
def retargeter() -> Retargeter:
    return Retargeter.load("allegro_right")


def _mid_pose(r: Retargeter, T: int) -> np.ndarray:
    return np.tile((r.lower + r.upper) / 2, (T, 1))


def _hand_matching(r: Retargeter, q: np.ndarray, extra_m: float) -> np.ndarray:
    """Human keypoints whose wrist→tip targets are the robot's own wrist→tip vectors, ``extra_m`` longer."""
    with torch.no_grad():
        r_robot = r.objective.robot_vectors(torch.as_tensor(q)).numpy()  # (T, V, 3)
    p = np.zeros((q.shape[0], 21, 3))
    for i, v in enumerate(r.config.vectors):
        if v.links[0] == r.config.wrist_link and v.human[0] == 0 and v.human[1] in (4, 8, 12, 16, 20):
            length = np.linalg.norm(r_robot[:, i], axis=-1, keepdims=True)
            p[:, v.human[1]] = r_robot[:, i] / length * (length + extra_m) / r.config.objective.beta
    return p


def test_wrist_tip_error_is_the_added_length(retargeter):
    r = retargeter
    q = np.clip(np.zeros((3, len(r.joint_names))), r.lower, r.upper)  # fingers straight: no thumb near a tip
    metrics = quality_metrics(r, _hand_matching(r, q, ERROR_MM * 1e-3), q)
    assert metrics["wrist_tip_error_mm"]["mean"] == pytest.approx(ERROR_MM, abs=1e-9)
    assert metrics["wrist_tip_error_mm"]["p95"] == pytest.approx(ERROR_MM, abs=1e-9)


def test_exact_hand_gives_zero_errors_and_no_pinch(retargeter):
    r = retargeter
    q = np.clip(np.zeros((2, len(r.joint_names))), r.lower, r.upper)
    metrics = quality_metrics(r, _hand_matching(r, q, 0.0), q)
    assert metrics["wrist_tip_error_mm"]["mean"] == pytest.approx(0.0, abs=1e-9)
    # The human tips are the robot's divided by β, far apart (> ε): every s1 target is β·d = the robot length.
    assert metrics["thumb_finger_error_mm"]["mean"] == pytest.approx(0.0, abs=1e-9)
    assert metrics["pinch_preserved"] == {"share": None, "human_pinch_pairs": 0}
    assert json.loads(json.dumps(metrics)) == metrics  # plain floats and ints only


def test_jitter_is_the_mean_absolute_second_difference(retargeter):
    r = retargeter
    T, N = 6, len(r.joint_names)
    a = np.linspace(-1e-3, 2e-3, N)  # q_t = mid + a·t², so Δ²q = 2a at every step
    t = np.arange(T)[:, None]
    q = _mid_pose(r, T) + a * t**2
    metrics = quality_metrics(r, np.zeros((T, 21, 3)), q)
    assert metrics["jitter"] == pytest.approx(np.abs(2 * a).mean(), rel=1e-9)
    assert metrics["frames"] == T
    assert metrics["limit_violations"] == 0


def test_jitter_needs_three_frames(retargeter):
    q = _mid_pose(retargeter, 2)
    assert quality_metrics(retargeter, np.zeros((2, 21, 3)), q)["jitter"] is None


def test_limit_violations_count_entries_beyond_the_slack(retargeter):
    r = retargeter
    q = _mid_pose(r, 4)
    q[1, 3] = r.upper[3] + 1e-3  # counted
    q[2, 5] = r.lower[5] - 1e-3  # counted
    q[3, 7] = r.upper[7] + 1e-10  # within the 1e-9 slack: not counted
    q[0, 0] = r.lower[0]  # on the limit: not counted
    assert quality_metrics(r, np.zeros((4, 21, 3)), q)["limit_violations"] == 2


def _stub(r: Retargeter, len_robot: np.ndarray, len_target: np.ndarray, d_human: np.ndarray):
    """A retargeter whose robot and target vectors lie along x with the given lengths, (T, V)."""

    def along_x(lengths):
        v = torch.zeros(*lengths.shape, 3, dtype=torch.float64)
        v[..., 0] = torch.as_tensor(lengths)
        return v

    targets = SimpleNamespace(target=along_x(len_target), human_distance=torch.as_tensor(d_human))
    return SimpleNamespace(
        config=r.config,
        joint_names=r.joint_names,
        lower=r.lower,
        upper=r.upper,
        dtype=r.dtype,
        device=r.device,
        targets=lambda p, q_ref: targets,
        objective=SimpleNamespace(robot_vectors=lambda q: along_x(len_robot)),
    )


def test_pinch_share_and_error_statistics_on_stated_lengths(retargeter):
    r = retargeter
    vectors = r.config.vectors
    s1 = [i for i, v in enumerate(vectors) if v.group == "s1"]
    wrist_tip = [i for i, v in enumerate(vectors) if v.links[0] == "wrist" and v.human[1] in (4, 8, 12, 16, 20)]
    T, V = 5, len(vectors)
    len_target = np.full((T, V), 0.1)
    len_robot = len_target.copy()
    # wrist→tip errors 1, 2, …, 20 mm over the 5 × 4 pairs: mean 10.5, p95 (linear) 19.05
    len_robot[:, wrist_tip] += (np.arange(1, 21).reshape(T, len(wrist_tip))) * 1e-3
    d_human = np.full((T, V), 0.05)
    d_human[0, s1[0]] = 0.010  # human pinch, robot closes to 1.5 cm: preserved
    d_human[1, s1[1]] = 0.015  # human pinch, robot stays 3 cm apart: lost
    d_human[2, s1[2]] = 0.019  # human pinch, robot 1.9 cm: preserved
    d_human[3, s1[0]] = 0.020  # not below 2 cm: not a pinch
    len_robot[0, s1[0]] = 0.015
    len_robot[1, s1[1]] = 0.030
    len_robot[2, s1[2]] = 0.019
    len_target[:, s1] = len_robot[:, s1] + 2e-3  # every s1 error is 2 mm
    stub = _stub(r, len_robot, len_target, d_human)
    metrics = quality_metrics(stub, np.zeros((T, 21, 3)), _mid_pose(r, T))
    assert metrics["wrist_tip_error_mm"]["mean"] == pytest.approx(10.5)
    assert metrics["wrist_tip_error_mm"]["p95"] == pytest.approx(19.05)
    assert metrics["thumb_finger_error_mm"]["mean"] == pytest.approx(2.0)
    assert metrics["pinch_preserved"]["human_pinch_pairs"] == 3
    assert metrics["pinch_preserved"]["share"] == pytest.approx(2 / 3)


@pytest.mark.parametrize(
    ("keypoints_shape", "qpos_shape", "field"),
    [((3, 21, 3), (2, 16), "qpos"), ((3, 21, 3), (3, 15), "qpos"), ((3, 20, 3), (3, 16), "p_wrist_keypoints")],
)
def test_mismatched_shapes_are_rejected(retargeter, keypoints_shape, qpos_shape, field):
    with pytest.raises(InvalidInput, match=field):
        quality_metrics(retargeter, np.zeros(keypoints_shape), np.zeros(qpos_shape))


def _slow_joints(T: int) -> np.ndarray:
    """(T, 3) sinusoids of 200-frame periods in different phases: a motion slow next to every filter tested."""
    t = np.arange(T)[:, None]
    return 0.5 * np.sin(2 * np.pi * t / 200 + np.array([0.0, 1.0, 2.0]))


@pytest.mark.parametrize("shift", [0, 3, 7])
def test_lag_of_a_shifted_signal_is_the_shift(shift):
    ref = _slow_joints(400)
    q = np.vstack([np.repeat(ref[:1], shift, axis=0), ref[: len(ref) - shift]])  # q[t] = ref[t − shift]
    assert lag_frames(q, ref) == pytest.approx(shift, abs=0.01)  # the parabola: within a hundredth


@pytest.mark.parametrize(("alpha", "delay"), [(0.2, 4.0), (0.5, 1.0)])
def test_lag_of_an_ema_is_its_group_delay(alpha, delay):
    """y += α·(x − y) delays a slow signal by (1 − α)/α frames; the sub-frame fit finds it to a tenth."""
    ref = _slow_joints(600)
    f = JointFilter(FilterParams(kind="lowpass", alpha=alpha))
    q = np.stack([f(x) for x in ref])
    assert lag_frames(q, ref) == pytest.approx(delay, abs=0.1)


def test_lag_in_quality_metrics_only_with_a_reference(retargeter):
    T = 40
    q = np.tile(_mid_pose(retargeter, 1), (T, 1)) + 0.1 * np.sin(np.arange(T) / 5)[:, None]
    assert "lag_frames" not in quality_metrics(retargeter, np.zeros((T, 21, 3)), q)
    lagged = np.vstack([q[:2], q[:-2]])
    assert quality_metrics(retargeter, np.zeros((T, 21, 3)), lagged, q_reference=q)["lag_frames"] == pytest.approx(
        2.0, abs=0.01
    )


def test_motion_lag_is_the_delay_behind_the_human_tips(retargeter):
    """The human hand moves as the robot does at q[t]; the robot delivered 3 frames late lags 3 behind it."""
    r = retargeter
    T, shift = 200, 3
    mid, half = (r.lower + r.upper) / 2, (r.upper - r.lower) / 4
    q = mid + half * np.sin(2 * np.pi * np.arange(T)[:, None] / 80 + np.arange(len(mid)))
    human = _hand_matching(r, q, 0.0)
    assert quality_metrics(r, human, q)["motion_lag_frames"] == pytest.approx(0.0, abs=0.01)
    late = np.vstack([np.repeat(q[:1], shift, axis=0), q[:-shift]])
    assert quality_metrics(r, human, late)["motion_lag_frames"] == pytest.approx(shift, abs=0.05)
