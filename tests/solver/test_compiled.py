"""The compiled CPU path must do the torch reference's arithmetic: same derivatives, same solutions."""

from pathlib import Path

import numpy as np
import pytest
import torch

from handretarget import Retargeter
from handretarget.solver.compiled import FrameTargets, _evaluate, pack

FIXTURE = Path(__file__).resolve().parents[2] / "fixtures" / "synthetic_sequences.npz"


@pytest.fixture(scope="module")
def keypoints():
    data = np.load(FIXTURE)
    rng = np.random.default_rng(3)
    seq = np.concatenate([data["open_close"], data["pinch"], data["wave"]])
    return seq[rng.choice(len(seq), 40, replace=False)]


@pytest.fixture(scope="module")
def retargeters():
    return Retargeter.load("allegro_right", backend="torch"), Retargeter.load("allegro_right", backend="compiled")


def test_derivatives_match_torch(retargeters, keypoints):
    ref, _ = retargeters
    p_wrist, _ = ref.to_wrist_keypoints(keypoints, frame="wrist", landmarks="world")
    rng = np.random.default_rng(0)
    q = ref.lower + rng.random((len(p_wrist), 16)) * (ref.upper - ref.lower)
    targets_t = ref.targets(torch.from_numpy(p_wrist), torch.zeros(len(q), 16, dtype=torch.float64))
    cost, grad, H, G = ref.objective.derivatives(torch.from_numpy(q), targets_t)
    targets = ref.targets(p_wrist, np.zeros((len(q), 16)))
    packed = pack(ref.model, ref.vectors)
    p = ref.config.objective
    worst = 0.0
    for b in range(len(q)):
        g, Hb, Gb = np.empty(16), np.empty((16, 16)), np.empty((16, 16))
        f = FrameTargets(
            targets.target[b], targets.weight[b], targets.direction[b], targets.q_ref[b], targets.angle_weight[b]
        )
        c = _evaluate(q[b], packed, f, p.gamma, p.angle_smoothing, True, g, Hb, Gb)
        assert c == pytest.approx(float(cost[b]), rel=1e-12)
        worst = max(worst, np.abs(g - grad[b].numpy()).max(), np.abs(Hb - H[b].numpy()).max())
        worst = max(worst, np.abs(Gb - G[b].numpy()).max())
    assert worst < 1e-12


def test_batch_solutions_match_torch(retargeters, keypoints):
    ref, fast = retargeters
    a = ref.retarget_batch(keypoints, frame="wrist")
    b = fast.retarget_batch(keypoints, frame="wrist")
    assert np.array_equal(a.converged, b.converged)
    assert np.abs(a.qpos - b.qpos).max() < 1e-6
    assert np.abs(a.cost - b.cost).max() < 1e-10


def test_streaming_matches_torch(retargeters, keypoints):
    ref, fast = retargeters
    ref.reset()
    fast.reset()
    diffs = [ref.retarget(k, frame="wrist").qpos - fast.retarget(k, frame="wrist").qpos for k in keypoints]
    assert np.abs(diffs).max() < 1e-6


def test_compiled_solves_leave_torch_threads_alone():
    """numba's OpenMP pool starts on the first parallel solve (or thread query) and sets the process's
    OpenMP thread count, which torch reads; a fresh process shows whether that leaks."""
    import subprocess
    import sys

    code = (
        "import numpy as np, torch; torch.set_num_threads(1)\n"
        "from handretarget.retarget.vector import Retargeter\n"
        "r = Retargeter.load('allegro_right')\n"
        "kp = np.load('fixtures/synthetic_sequences.npz')['pinch'][:8]\n"
        "r.retarget_batch(kp, frame='wrist', sequence=True); r.retarget_batch(kp, frame='wrist')\n"
        "print(torch.get_num_threads())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    assert out.stdout.strip().splitlines()[-1] == "1"
