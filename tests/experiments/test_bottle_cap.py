"""The bottle-cap experiment: the scene's friction, the physics of a scripted gait (a competent one unscrews the
cap, one that misses it does not), one short trial per mapping, and its plots."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from handretarget.experiments import bottle_cap
from handretarget.experiments.bottle_cap_plots import plot_bottle_cap
from handretarget.sim.bottle import Bottle, BottleSpec

MAPPINGS = list(bottle_cap.MAPPINGS)


@pytest.mark.parametrize(("torque", "turns"), [(0.07, False), (0.13, True)])
def test_the_cap_holds_below_its_friction_torque_and_turns_above_it(torque: float, turns: bool) -> None:
    client = pb.connect(pb.DIRECT)
    try:
        bottle = Bottle(client, np.zeros(3), BottleSpec(friction_torque=0.1))
        for _ in range(120):  # 0.5 s
            pb.applyExternalTorque(
                bottle.body, bottle.cap_link, [0.0, 0.0, torque], pb.LINK_FRAME, physicsClientId=client
            )
            pb.stepSimulation(physicsClientId=client)
        assert bool(bottle.cap_angle() > np.radians(10.0)) is turns
        assert bottle.cap_angle() >= 0.0  # counter-clockwise from above counts up
    finally:
        pb.disconnect(client)


def test_a_competent_scripted_gait_turns_the_cap_stroke_by_stroke() -> None:
    # a third of the experiment's full turn: the same strokes, half the simulated time (the suite's slowest test)
    tr = bottle_cap.scripted(time_limit_s=40.0, target_deg=120.0)
    assert tr.success and tr.cap_deg[-1] >= 120.0
    assert 10.0 < tr.time_to_target_s < 40.0  # several strokes, not one shove
    starts = bottle_cap.PHASES.index(bottle_cap.STROKE[0][0])  # a stroke begins
    assert ((tr.phase[1:] == starts) & (tr.phase[:-1] != starts)).sum() >= 3
    assert tr.twist_share > 0.8  # the twists turn it, not the approach or the releases


@pytest.mark.parametrize(
    ("offset", "rho_grip"),
    [((0.015, 0.0, 0.0), bottle_cap.RHO_GRIP), (None, 0.040)],  # pads 1.5 cm too low; 1 cm outside the cap
    ids=["below_the_cap", "outside_the_cap"],
)
def test_a_gait_that_misses_the_cap_does_not_turn_it(offset, rho_grip: float) -> None:
    tr = bottle_cap.scripted(None if offset is None else np.array(offset), rho_grip=rho_grip, time_limit_s=8.0)
    assert not tr.success
    assert abs(tr.cap_deg[-1]) < 20.0


@pytest.mark.parametrize("mapping", MAPPINGS)
def test_one_short_trial_per_mapping(mapping: str, tmp_path) -> None:
    tr = bottle_cap.trajectory(0, mapping, time_limit_s=6.0)
    T = len(tr.time_s)
    assert round(6.0 * 50) == T and np.allclose(np.diff(tr.time_s), 0.02)
    assert tr.qpos.shape == (T, 16) and tr.error_m.shape == (T, 3) and tr.cap_deg.shape == (T,)
    assert np.isfinite(tr.qpos).all() and np.isfinite(tr.error_m).all() and np.isfinite(tr.cap_deg).all()
    assert (tr.qpos >= tr.lower - 1e-9).all() and (tr.qpos <= tr.upper + 1e-9).all()
    seen = {bottle_cap.PHASES[p] for p in np.unique(tr.phase)}
    assert {"approach", "regrasp", "close"} <= seen  # 6 s reach the first stroke whichever mapping runs
    if mapping.startswith("hybrid"):
        assert ((tr.k >= 0.0) & (tr.k <= 1.0)).all()
    else:
        assert np.isnan(tr.k).all()
    if mapping == "cartesian":  # the index and middle pads follow the operator's eye onto their places
        regrasp = np.flatnonzero(tr.phase == bottle_cap.PHASES.index("regrasp"))
        assert (tr.error_m[regrasp[-1], 1:] < 0.008).all()
    paths = plot_bottle_cap(tmp_path, tr)
    assert [p.name for p in paths] == [f"bottle_cap_{mapping}.png", f"bottle_cap_{mapping}_q.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_rows_and_table() -> None:
    rows = bottle_cap.run(1, mappings=("joint",), time_limit_s=1.0, target_deg=1e6)
    (row,) = rows
    assert (row.mapping, row.trials, row.successes, row.mean_time_s) == ("joint", 1, 0, None)
    table = bottle_cap.format_table(rows)
    assert "| joint | 0/1 | — |" in table and "2/7 | 125.4" in table
    assert row.twist_pct == 0.0  # 1 s is within the approach: no twist yet
