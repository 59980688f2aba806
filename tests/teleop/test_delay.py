"""The delay model (range, mean, distribution, reproducibility, collapse handling) and the FIFO link."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError
from scipy import stats
from scipy.special import gamma

from handretarget.errors import InvalidInput
from handretarget.teleop.chaos import LCG_A, LCG_C, LCG_M, Lcg, LogisticTable
from handretarget.teleop.delay import DelayGenerator, DelayLine, DelayParams, solve_exponent

N = 20_000
REPO_ROOT = Path(__file__).resolve().parents[2]


def _base(gen: DelayGenerator, jitter: np.ndarray) -> np.ndarray:
    """Undo the scaling and the k power: the base variable y in (0, 1)."""
    lo, hi = gen.params.jitter_min_s, gen.params.jitter_max_s
    return ((jitter - lo) / (hi - lo)) ** (1.0 / gen.exponent)


# --- reproducibility -------------------------------------------------------------------------------------


def test_same_seed_same_sequence_different_seed_different():
    a = DelayGenerator(DelayParams(seed=7)).jitter(500)
    b = DelayGenerator(DelayParams(seed=7)).jitter(500)
    c = DelayGenerator(DelayParams(seed=8)).jitter(500)
    np.testing.assert_array_equal(a, b)
    assert np.mean(a == c) < 0.01


def test_same_seed_same_sequence_in_another_process():
    code = (
        "from handretarget.teleop.delay import DelayGenerator, DelayParams\n"
        "g = DelayGenerator(DelayParams(seed=12345, distribution='uniform'))\n"
        "print(repr([g.next() for _ in range(50)]))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, check=True)
    g = DelayGenerator(DelayParams(seed=12345, distribution="uniform"))
    assert out.stdout.strip() == repr([g.next() for _ in range(50)])


def test_lcg_uses_the_numerical_recipes_constants():
    assert (LCG_A, LCG_C, LCG_M) == (1664525, 1013904223, 2**32)
    lcg = Lcg(0)
    assert lcg.next_u32() == 1013904223
    assert lcg.next_u32() == (1664525 * 1013904223 + 1013904223) % 2**32


# --- range, mean, distribution ---------------------------------------------------------------------------


@pytest.mark.parametrize("distribution", ["arcsine", "uniform"])
def test_values_within_range(distribution):
    p = DelayParams(jitter_min_s=0.1, jitter_max_s=0.3, jitter_mean_s=0.15, constant_s=2.0, distribution=distribution)
    g = DelayGenerator(p)
    j = g.jitter(N)
    assert j.min() >= 0.1 and j.max() <= 0.3
    assert j.max() - j.min() > 0.19  # spans the range, not a sliver of it
    totals = np.array([g.next() for _ in range(1000)])
    assert totals.min() >= 2.1 and totals.max() <= 2.3


@pytest.mark.parametrize("distribution", ["arcsine", "uniform"])
def test_sample_mean_within_two_percent(distribution):
    g = DelayGenerator(DelayParams(distribution=distribution))
    mean = g.jitter(N).mean()
    assert abs(mean - 0.2) < 0.02 * 0.2
    assert abs(np.mean([g.next() for _ in range(N)]) - 3.2) < 0.02 * 0.2


def test_uniform_option_passes_ks_against_uniform():
    g = DelayGenerator(DelayParams(distribution="uniform", seed=3))
    y = _base(g, g.jitter(N))
    assert stats.kstest(y, "uniform").pvalue > 0.01
    # The arcsine law is far from uniform, so the same test does tell them apart.
    raw = LogisticTable(3).draw(N)
    assert stats.kstest(raw, "uniform").pvalue < 1e-6


def test_arcsine_option_passes_ks_against_arcsine():
    raw = LogisticTable(3).draw(N)
    assert stats.kstest(raw, stats.arcsine.cdf).pvalue > 0.01
    g = DelayGenerator(DelayParams(distribution="arcsine", seed=3))
    assert stats.kstest(_base(g, g.jitter(N)), stats.arcsine.cdf).pvalue > 0.01


def test_exponent_solves_the_exact_moment():
    # Uniform: E[y^k] = 1/(k+1) = m gives k = (max − mean)/(mean − min); the midpoint gives k = 1.
    assert solve_exponent(DelayParams(distribution="uniform")) == pytest.approx(0.3 / 0.2, rel=1e-12)
    assert solve_exponent(DelayParams(distribution="uniform", jitter_mean_s=0.25)) == pytest.approx(1.0, rel=1e-12)
    k = solve_exponent(DelayParams(distribution="arcsine"))
    assert gamma(k + 0.5) / (math.sqrt(math.pi) * gamma(k + 1)) == pytest.approx(0.4, rel=1e-10)
    assert k == pytest.approx(1.7241157, rel=1e-6)
    # The arcsine midpoint is also k = 1: E[y] = 1/2 for a law symmetric about 1/2.
    assert solve_exponent(DelayParams(jitter_mean_s=0.25)) == pytest.approx(1.0, rel=1e-12)


def test_jitter_free_link_when_min_max_mean_coincide():
    g = DelayGenerator(DelayParams(jitter_min_s=0.1, jitter_max_s=0.1, jitter_mean_s=0.1))
    np.testing.assert_array_equal(g.jitter(100), np.full(100, 0.1))
    assert g.next() == pytest.approx(3.1)


# --- floating-point collapse of the map ------------------------------------------------------------------


@pytest.mark.parametrize("x0", [0.75, 0.5, 0.0, 0.25, 1.0])
def test_forced_fixed_point_is_detected_and_reseeded(x0):
    g = DelayGenerator(DelayParams(), map_start=x0)
    j = g.jitter(5000)
    assert g.reseeds == 1
    assert len(np.unique(j)) > 4990  # no value stuck repeating
    assert np.all(np.diff(j[-200:]) != 0)
    assert abs(j.mean() - 0.2) < 0.02 * 0.2


def test_fixed_point_without_detection_would_stick():
    # The pitfall itself: in doubles these orbits stop moving at once.
    for x0, stuck in [(0.75, 0.75), (0.5, 0.0), (0.0, 0.0)]:
        x = x0
        for _ in range(3):
            x = 4.0 * x * (1.0 - x)
        assert x == stuck


def test_no_reseeds_on_a_normal_seed():
    t = LogisticTable(0)
    t.draw(N)
    assert t.reseeds == 0


# --- FIFO link -------------------------------------------------------------------------------------------


class StubDelays:
    """Delays from a list, to force a fast packet right behind a slow one."""

    def __init__(self, delays):
        self._it = iter(delays)

    def next(self) -> float:
        return next(self._it)


def test_fifo_holds_a_fast_packet_behind_a_slow_one():
    line = DelayLine(StubDelays([5.0, 1.0, 0.1, 3.0]))
    sent = [line.send(name, t) for name, t in [("a", 0.0), ("b", 0.5), ("c", 1.0), ("d", 3.0)]]
    assert [d.t_due for d in sent] == [5.0, 1.5, 1.1, 6.0]
    assert [d.t_release for d in sent] == [5.0, 5.0, 5.0, 6.0]
    assert [d.delay_s for d in sent] == [5.0, 4.5, 4.0, 3.0]
    assert line.receive(4.999) == []
    assert [d.packet for d in line.receive(5.0)] == ["a", "b", "c"]
    assert line.pending == 1
    assert [d.packet for d in line.receive(100.0)] == ["d"]
    assert line.receive(200.0) == []


def test_fifo_keeps_order_with_the_real_generator():
    g = DelayGenerator(DelayParams(seed=5))
    drawn = []

    class Recording:
        def next(self) -> float:
            drawn.append(g.next())
            return drawn[-1]

    line = DelayLine(Recording())
    t_send = np.arange(2000) * 0.001  # 1 kHz commands, 0–0.5 s jitter: due times cross constantly
    scheduled = [line.send(i, float(t)) for i, t in enumerate(t_send)]
    due = np.array([d.t_due for d in scheduled])
    assert np.sum(np.diff(due) < 0) > 100  # the raw due times would reorder
    received = []
    for now in np.arange(0.0, 6.0, 0.01):
        batch = line.receive(float(now))
        for d in batch:
            assert d.t_release <= now < d.t_release + 0.01 + 1e-9  # at the first receive at or after release
        received += batch
    assert [d.packet for d in received] == list(range(2000))
    release = np.array([d.t_release for d in received])
    assert np.all(np.diff(release) >= 0)
    assert np.all(np.array([d.delay_s for d in received]) >= np.array(drawn) - 1e-12)
    assert line.pending == 0


def test_send_and_receive_reject_bad_times():
    line = DelayLine(StubDelays([1.0, 1.0, 1.0, 1.0]))
    line.send("a", 2.0)
    with pytest.raises(InvalidInput, match="t_send"):
        line.send("b", 1.0)
    with pytest.raises(InvalidInput, match="t_send"):
        line.send("b", math.nan)
    with pytest.raises(InvalidInput, match="now"):
        line.receive(math.inf)
    with pytest.raises(InvalidInput, match="delay"):
        DelayLine(StubDelays([-0.1])).send("x", 0.0)
    assert line.pending == 1
    line.reset()
    assert line.pending == 0
    assert line.send("c", 0.0).t_release == 1.0  # the clock and the previous release are forgotten


# --- parameters ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"jitter_mean_s": 0.6}, "jitter_mean_s"),
        ({"jitter_mean_s": 0.5}, "jitter_mean_s"),
        ({"jitter_mean_s": 0.0}, "jitter_mean_s"),
        ({"jitter_min_s": 0.6, "jitter_max_s": 0.5}, "jitter_min_s"),
        ({"jitter_min_s": -0.1}, "jitter_min_s"),
        ({"jitter_max_s": -0.1}, "jitter_max_s"),
        ({"constant_s": -1.0}, "constant_s"),
        ({"constant_s": math.inf}, "constant_s"),
        ({"table_size": 0}, "table_size"),
        ({"seed": -1}, "seed"),
        ({"seed": 2**32}, "seed"),
        ({"distribution": "gaussian"}, "distribution"),
        ({"jitter_mean_s": 1e-15}, "jitter_mean_s"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(InvalidInput, match=field):
        DelayParams(**kwargs)


def test_params_are_frozen_and_closed():
    p = DelayParams()
    assert (p.constant_s, p.jitter_min_s, p.jitter_max_s, p.jitter_mean_s) == (3.0, 0.0, 0.5, 0.2)
    assert (p.table_size, p.seed, p.distribution) == (64, 0, "arcsine")
    with pytest.raises(ValidationError, match="frozen"):
        p.seed = 1
    with pytest.raises(InvalidInput, match="jitter_sd"):
        DelayParams(jitter_sd=0.1)
