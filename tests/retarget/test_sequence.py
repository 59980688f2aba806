"""retarget_batch(sequence=True): warm-started runs in parallel, the streaming session's answers."""

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.retarget.vector import Retargeter


@pytest.fixture(scope="module")
def pair():
    return Retargeter.load("allegro_right"), Retargeter.load("allegro_right", backend="torch")


@pytest.fixture(scope="module")
def sequence(synthetic_sequences):
    return np.concatenate([synthetic_sequences["pinch"][::3], synthetic_sequences["wave"][::3]])  # 80 frames


def test_compiled_runs_match_the_torch_reference(pair, sequence):
    compiled, torch_path = pair
    a = compiled.retarget_batch(sequence, frame="wrist", sequence=True, runs=3)
    b = torch_path.retarget_batch(sequence, frame="wrist", sequence=True, runs=3)
    np.testing.assert_allclose(a.qpos, b.qpos, atol=1e-6)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    assert a.converged.all()


def test_each_run_is_a_streaming_session(pair, sequence):
    r = pair[0]
    out = r.retarget_batch(sequence, frame="wrist", sequence=True, runs=2)
    for start, stop in ((0, 40), (40, 80)):  # 80 frames in 2 runs
        session = r.new_session()
        streamed = np.array([session.retarget(p, frame="wrist").qpos_raw for p in sequence[start:stop]])  # no filter
        np.testing.assert_allclose(out.qpos[start:stop], streamed, atol=1e-12)


def test_warm_starts_take_fewer_iterations_than_cold_solves(pair, sequence):
    r = pair[0]
    warm = r.retarget_batch(sequence, frame="wrist", sequence=True, runs=2)
    cold = r.retarget_batch(sequence, frame="wrist")
    assert warm.iterations.mean() < cold.iterations.mean()
    assert (warm.qpos >= r.lower - 1e-12).all() and (warm.qpos <= r.upper + 1e-12).all()


@pytest.mark.parametrize("runs", [0, -1, 1.5, True])
def test_bad_runs(pair, sequence, runs):
    with pytest.raises(InvalidInput, match="runs"):
        pair[0].retarget_batch(sequence, frame="wrist", sequence=True, runs=runs)


def test_runs_need_sequence(pair, sequence):
    with pytest.raises(InvalidInput, match="sequence=True"):
        pair[0].retarget_batch(sequence, frame="wrist", runs=2)


def test_more_runs_than_frames(pair, sequence):
    out = pair[0].retarget_batch(sequence[:3], frame="wrist", sequence=True, runs=8)
    assert out.qpos.shape == (3, 16) and out.converged.all()


# -- trajectory mode ---------------------------------------------------------------------------------------
def _energy(r: Retargeter, p_wrist: np.ndarray, q: np.ndarray) -> float:
    """Σ_t C_t(q_t) + s·Σ_t ‖q_{t+1} − q_t‖², the trajectory mode's objective (C_t as a batch solves it)."""
    import torch

    q_t = torch.as_tensor(q, dtype=torch.float64)
    targets = r.targets(torch.as_tensor(p_wrist, dtype=torch.float64), torch.zeros_like(q_t))
    frames = float(r.objective.cost(q_t, targets).sum())
    return frames + r.config.objective.smoothness * float((np.diff(q, axis=0) ** 2).sum())


def test_trajectory_lowers_the_coupled_objective_and_the_jitter(pair, sequence):
    r = pair[0]
    per_frame = r.retarget_batch(sequence, frame="wrist", sequence=True)
    smooth = r.retarget_batch(sequence, frame="wrist", trajectory=True)
    assert _energy(r, sequence, smooth.qpos) < _energy(r, sequence, per_frame.qpos)
    jitter = [float(np.abs(np.diff(x.qpos, 2, axis=0)).mean()) for x in (per_frame, smooth)]
    assert jitter[1] < 0.9 * jitter[0], jitter  # measured 0.87 at the shipped smoothness 0.05
    assert (smooth.qpos >= r.lower - 1e-12).all() and (smooth.qpos <= r.upper + 1e-12).all()
    assert smooth.converged.all()


def test_trajectory_compiled_matches_torch(pair, sequence):
    a = pair[0].retarget_batch(sequence[:30], frame="wrist", trajectory=True)
    b = pair[1].retarget_batch(sequence[:30], frame="wrist", trajectory=True)
    np.testing.assert_allclose(a.qpos, b.qpos, atol=1e-6)


def test_trajectory_refuses_other_batch_options(pair, sequence):
    for kw in ({"sequence": True}, {"runs": 2}, {"n_starts": 3}):
        with pytest.raises(InvalidInput, match="trajectory"):
            pair[0].retarget_batch(sequence, frame="wrist", trajectory=True, **kw)
    one = pair[0].retarget_batch(sequence[:1], frame="wrist", trajectory=True)
    assert one.qpos.shape == (1, 16)
