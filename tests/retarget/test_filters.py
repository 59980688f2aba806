"""The output filters of a streaming session (``app/retarget/filters.py``)."""

import numpy as np
import pytest

from handretarget.retarget.filters import FilterParams, JointFilter


def jitter(q: np.ndarray) -> float:
    """Mean |Δ²q| (rad) of a (T, N) joint trajectory: how much it shakes from frame to frame."""
    return float(np.abs(np.diff(q, n=2, axis=0)).mean())


FILTERS = {
    "lowpass": FilterParams(kind="lowpass", alpha=0.3),
    "one_euro": FilterParams(kind="one_euro", min_cutoff=1.0, beta=0.3),
}


def noisy_joints(seed: int = 0) -> np.ndarray:
    """(200, 4) a smooth joint motion at 30 Hz plus 0.02 rad white noise."""
    t = np.arange(200) / 30.0
    smooth = 0.6 * np.sin(2 * np.pi * 0.4 * t[:, None] + np.arange(4))
    return smooth + np.random.default_rng(seed).normal(0.0, 0.02, smooth.shape)


@pytest.mark.parametrize("kind", FILTERS, ids=FILTERS)
def test_filter_smooths_and_stays_in_range(kind: str) -> None:
    q = noisy_joints()
    f = JointFilter(FILTERS[kind])
    out = np.array([f(x) for x in q])
    print(f"{kind}: mean |Δ²q| in {jitter(q):.4f} → out {jitter(out):.4f} rad")
    assert jitter(out) < 0.5 * jitter(q)
    assert (out >= q.min(0)).all() and (out <= q.max(0)).all()
    np.testing.assert_array_equal(out[0], q[0])  # the first sample passes through


@pytest.mark.parametrize("kind", FILTERS, ids=FILTERS)
def test_filter_reset_forgets_history(kind: str) -> None:
    q = noisy_joints(seed=1)
    f = JointFilter(FILTERS[kind])
    for x in q[:50]:
        f(x)
    assert not np.array_equal(f(q[50]), q[50])  # history pulls the output away from the input
    f.reset()
    after = np.array([f(x) for x in q[50:80]])
    fresh = JointFilter(FILTERS[kind])
    np.testing.assert_array_equal(after, np.array([fresh(x) for x in q[50:80]]))
    np.testing.assert_array_equal(after[0], q[50])


def test_one_euro_uses_timestamps() -> None:
    q = noisy_joints(seed=2)[:20]
    by_rate = JointFilter(FilterParams(kind="one_euro", rate_hz=30.0))
    by_time = JointFilter(FilterParams(kind="one_euro", rate_hz=1000.0))
    slow = JointFilter(FilterParams(kind="one_euro", rate_hz=1000.0))
    a = [by_rate(x) for x in q]
    b = [by_time(x, t=i / 30.0) for i, x in enumerate(q)]
    c = [slow(x) for x in q]
    np.testing.assert_allclose(b, a, rtol=1e-12)  # timestamps 1/30 s apart replace the 1000 Hz default
    assert np.abs(np.array(c) - np.array(a)).max() > 1e-3




def test_shipped_allegro_filters_and_a_session_may_choose_another(right_retargeter, synthetic_sequences) -> None:
    """allegro_right's streams go through its One-Euro filter; ``new_session(filter=...)`` replaces it."""
    hands = synthetic_sequences["wave"][:20]
    assert right_retargeter.config.filter.kind == "one_euro"
    shipped, plain = right_retargeter.new_session(), right_retargeter.new_session(filter=FilterParams())
    a = [shipped.retarget(p, frame="wrist") for p in hands]
    b = [plain.retarget(p, frame="wrist") for p in hands]
    np.testing.assert_array_equal([x.qpos_raw for x in a], [x.qpos_raw for x in b])  # the same solves
    limiter = right_retargeter.limiter()  # unfiltered: only the command limiter, a frame at 30 Hz apart
    limited = [limiter(x.qpos_raw, (k + 1) / 30) for k, x in enumerate(b)]
    np.testing.assert_allclose([x.qpos for x in b], limited, rtol=0, atol=1e-12)  # its clock adds 1/30 a frame
    assert max(np.abs(x.qpos - x.qpos_raw).max() for x in a) > 1e-3  # the filter moved the output
