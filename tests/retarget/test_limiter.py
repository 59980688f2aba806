"""The command limiter: never a step above the velocity limit at the stream's time step, never a change of
velocity above the acceleration limit, no overshoot of a still target, and every shipped config's stream of
the recording within its URDF's velocities."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.errors import ConfigError
from handretarget.retarget.limiter import DEFAULT_VELOCITY, RAMP_S, CommandLimiter, LimitParams, steps_over
from handretarget.retarget.mappers import load_mapper, load_mapper_config
from handretarget.stream import Stream
from tests.conftest import shipped_configs

N = 4
LOWER, UPPER = np.full(N, -1.0), np.full(N, 1.0)
V, A = np.array([1.0, 2.0, 3.0, 0.5]), np.array([20.0, 40.0, 60.0, 10.0])


def _limiter() -> CommandLimiter:
    return CommandLimiter(V, A, LOWER, UPPER, max_step_s=0.1)


@pytest.mark.parametrize("seed", range(20))
def test_random_targets_and_clocks_never_move_it_faster_than_the_velocity_limits(seed: int) -> None:
    """Random targets with one-frame jumps across the whole range (beyond the joint limits too), and time
    steps that repeat, go backwards, or leave gaps of seconds."""
    rng = np.random.default_rng(seed)
    limiter, t, q_prev, t_prev = _limiter(), 0.0, None, -np.inf
    for _ in range(300):
        t += rng.choice([0.0, -0.01, 1 / 30, 1 / 30, 1 / 60, 2.0, rng.uniform(0, 0.2)])
        target = rng.uniform(-1.5, 1.5, N) if rng.random() < 0.2 else (q_prev if q_prev is not None else np.zeros(N))
        q = limiter(target + rng.normal(0, 0.01, N), t)
        assert np.isfinite(q).all() and (q >= LOWER).all() and (q <= UPPER).all()
        if q_prev is not None:
            dt = min(t - t_prev, 0.1)
            if dt <= 0:
                np.testing.assert_array_equal(q, q_prev)  # a repeated or backwards time holds the command
                continue
            assert (np.abs(q - q_prev) <= V * dt + 1e-12).all()
        q_prev, t_prev = q, max(t, t_prev)


@pytest.mark.parametrize("seed", range(20))
def test_at_a_steady_rate_the_velocity_changes_within_the_acceleration_limits(seed: int) -> None:
    """Braking ahead of each target and each joint limit: no step ever needs more than a·dt of change, even
    when a target lies beyond a joint limit. (With a changing time step, a stop at a joint limit planned at
    one step's length can need more at the next: the velocity limit still holds, the acceleration may not.)"""
    rng = np.random.default_rng(seed)
    limiter, dt = _limiter(), float(rng.choice([1 / 30, 1 / 60, 1 / 200]))
    q_prev, v_prev = None, np.zeros(N)
    for k in range(400):
        target = rng.uniform(-1.5, 1.5, N) if rng.random() < 0.1 else (q_prev if q_prev is not None else np.zeros(N))
        q = limiter(target + rng.normal(0, 0.01, N), k * dt)
        if q_prev is not None:
            v = (q - q_prev) / dt
            assert (np.abs(v) <= V + 1e-9).all() and (np.abs(v - v_prev) <= A * dt + 1e-9).all()
            v_prev = v
        q_prev = q


def test_a_still_target_is_reached_without_overshoot_and_the_first_frame_passes() -> None:
    limiter = _limiter()
    np.testing.assert_array_equal(limiter(np.zeros(N), 0.0), np.zeros(N))  # a first frame is the target itself
    target = np.array([0.9, -0.9, 0.5, 0.2])
    path = np.array([limiter(target, k / 100) for k in range(1, 400)])
    assert (np.diff(path * np.sign(target), axis=0) >= -1e-12).all()  # monotone: never back, never past
    assert (np.abs(path) <= np.abs(target) + 1e-12).all()
    np.testing.assert_allclose(path[-1], target, atol=1e-9)
    limiter.reset()
    np.testing.assert_array_equal(limiter(-target, 5.0), -target)  # after a reset, a first frame again


def test_a_gap_counts_as_max_step_s_and_a_jump_is_spread_over_frames() -> None:
    limiter = _limiter()
    limiter(np.zeros(N), 0.0)
    for k in range(1, 10):
        limiter(np.zeros(N), k / 30)
    q = limiter(np.ones(N), 100.0)  # 100 s later a target at the far end: one step of at most v · 0.1 s
    assert (np.abs(q) <= V * 0.1 + 1e-12).all() and (q > 0).all()
    assert not steps_over(np.stack([np.zeros(N), q]), np.array([0.0, 100.0]), V).any()


def test_a_time_that_is_not_finite_holds_the_command_and_never_restarts_it() -> None:
    limiter = _limiter()
    limiter(np.zeros(N), 0.0)
    for t in (np.nan, np.inf, -np.inf):
        np.testing.assert_array_equal(limiter(np.ones(N), t), np.zeros(N))  # held, not a first frame again
    q = limiter(np.ones(N), 1 / 30)
    assert (np.abs(q) <= V / 30 + 1e-12).all() and (q > 0).all()
    first = _limiter()
    np.testing.assert_array_equal(first(np.zeros(N), np.nan), np.zeros(N))  # a first frame passes in any case
    assert (np.abs(first(np.ones(N), 5.0)) <= V * 0.1 + 1e-12).all()


def test_steps_over_finds_the_steps_faster_than_the_limits() -> None:
    q = np.array([[0.0] * N, [0.01] * N, [0.2] * N])  # 0.01 rad in 1/30 s is within every joint's limit
    assert steps_over(q, np.array([0.0, 1 / 30, 2 / 30]), V).tolist() == [False, True]


def test_limits_come_from_the_urdf_and_a_config_may_set_or_refuse_them(tmp_path) -> None:
    allegro, leap = load_mapper("allegro_right"), load_mapper("leap_right")
    np.testing.assert_array_equal(allegro.velocity_limits[0], np.full(16, 3.14))  # the URDF's velocity="3.14"
    np.testing.assert_array_equal(leap.velocity_limits[0], np.full(16, 8.48))
    np.testing.assert_allclose(allegro.velocity_limits[1], np.full(16, 3.14 / RAMP_S))
    config = load_mapper_config("allegro_right")
    limits = LimitParams(velocity={"joint_0.0": 1.0}, acceleration=5.0)
    v, a = type(allegro)(config.model_copy(update={"limits": limits})).velocity_limits
    assert v[0] == 1.0 and (v[1:] == 3.14).all() and (a == 5.0).all()
    bad = config.model_copy(update={"limits": LimitParams(velocity={"joint_99": 1.0})})
    with pytest.raises(ConfigError, match=r"limits.velocity: \['joint_99'\] are not joints"):
        type(allegro)(bad)
    off = type(allegro)(config.model_copy(update={"limits": LimitParams(enabled=False)}))
    assert off.limiter() is None
    assert pytest.approx(np.pi) == DEFAULT_VELOCITY


def test_an_old_cartesian_limits_section_names_its_new_name(tmp_path) -> None:
    config = tmp_path / "old.yaml"
    config.write_text("extends: allegro_right_cartesian\nname: old\nlimits:\n  joint_1.0: [0.0, 1.0]\n")
    with pytest.raises(ConfigError, match="now called ik_ranges"):
        load_mapper(config)


@pytest.mark.parametrize("name", shipped_configs())
def test_every_shipped_config_streams_the_recording_within_its_velocity_limits(name, shared_trajectory) -> None:
    """The path ``retarget --stream``, ``video --stream`` and the service share (``Stream``), at 30 fps."""
    m = load_mapper(name)
    stream, t = Stream.of(m), np.arange(len(shared_trajectory)) / 30
    q = np.stack([stream.solve(name, p, frame="wrist", t=tk).qpos for p, tk in zip(shared_trajectory, t, strict=True)])
    solved = m.retarget_batch(shared_trajectory, frame="wrist", sequence=True).qpos
    raw_steps = steps_over(solved, t, m.velocity_limits[0])
    assert not steps_over(q, t, m.velocity_limits[0]).any()
    assert np.isfinite(q).all() and (q >= m.lower - 1e-12).all() and (q <= m.upper + 1e-12).all()
    print(f"{name}: {int(raw_steps.sum())} of {len(t) - 1} solver steps above the limits, 0 commanded")
