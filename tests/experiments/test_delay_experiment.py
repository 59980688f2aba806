"""The delay experiment: the same seeded trial in both modes, the table rows, refusals."""

from __future__ import annotations

import pytest

from handretarget.errors import InvalidInput
from handretarget.experiments.delay import DelayTrial, run_delay_trial, summarise_delay
from handretarget.retarget.mappers import load_mapper


@pytest.fixture(scope="module")
def mapper():
    return load_mapper("three_finger")


def test_seed_0_lifts_the_ball_in_both_modes_and_faster_with_the_display(mapper) -> None:
    direct = run_delay_trial(mapper, "direct", 0)
    predictive = run_delay_trial(mapper, "predictive", 0)
    assert direct.success and predictive.success, (direct, predictive)  # the README's table has both
    assert 3.0 < predictive.time_s < direct.time_s  # one uplink delay at least; direct also waits for feedback
    assert direct.time_s > predictive.time_s + 3.0  # at least one more round trip
    assert 3.0 < predictive.mean_delay_s < 3.5  # T_m = 3 s plus a jitter of mean 0.2 s


def test_rows_count_and_average() -> None:
    trials = [
        DelayTrial("direct", 0, True, 12.0, 0.25, 3.2), DelayTrial("direct", 1, False, None, 0.25, 3.2),
        DelayTrial("predictive", 0, True, 4.0, 0.3, 3.2), DelayTrial("predictive", 1, True, 5.0, None, 3.2),
    ]  # fmt: skip
    direct, predictive = summarise_delay(trials)
    assert (direct.trials, direct.successes, direct.mean_time_s) == (2, 1, 12.0)
    assert (predictive.successes, predictive.mean_time_s, predictive.mean_locked_closure) == (2, 4.5, 0.3)


def test_unknown_mode_is_refused(mapper) -> None:
    with pytest.raises(InvalidInput, match="mode: 'telepathy' is not one of"):
        run_delay_trial(mapper, "telepathy", 0)
