"""Master and slave scenes over the delayed link: the slave replays the master's commands, shifted by each
packet's delay, and its states come back through the downlink."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.retarget.mappers import load_mapper
from handretarget.teleop.delay import DelayGenerator, DelayParams
from handretarget.teleop.predictive import Teleop
from handretarget.teleop.scene import PALM_HEIGHT_M, Command, TeleopScene, workspace


@pytest.fixture(scope="module")
def mapper():
    return load_mapper("three_finger")


def scene(mapper) -> TeleopScene:
    return workspace(mapper)


def closing(n: int, mapper) -> list[Command]:
    """n commands at 30 Hz: the fingers closing from open to 1 rad flexion, the base still."""
    q = np.zeros((n, 9))
    q[:, [1, 4, 7]] = np.linspace(0.0, 1.0, n)[:, None]
    return [Command(k, k / 30.0, q[k], np.array([0.0, 0.0, PALM_HEIGHT_M])) for k in range(n)]


def test_the_slave_replays_the_master_shifted_by_each_packet_s_delay(mapper) -> None:
    params = DelayParams(seed=7)
    teleop = Teleop(
        scene(mapper), scene(mapper), DelayGenerator(params), DelayGenerator(params.model_copy(update={"seed": 8}))
    )
    commands = closing(60, mapper)
    master = [teleop.send(c) for c in commands]
    for c in commands:
        assert all(step.delivered.t_release <= c.t for step in teleop.slave_log)
        teleop.advance(c.t)
    assert len(teleop.slave_log) == 0  # 2 s of commands, every delay ≥ 3 s: nothing has arrived yet
    teleop.advance(100.0)
    log = teleop.slave_log
    assert [s.delivered.packet.seq for s in log] == list(range(60))  # all, in order
    for m, s in zip(master, log, strict=True):  # identical joint sequences, shifted in time
        np.testing.assert_array_equal(s.state.qpos, m.qpos)
        assert s.state.fingers_in_contact == m.fingers_in_contact
    expected = DelayGenerator(params)
    for s in log:  # each packet's due time is its own draw; release waits for the packet before it
        d = s.delivered
        assert d.t_due - d.t_send == pytest.approx(expected.next(), abs=1e-12)
        assert d.t_release >= d.t_due
    releases = [s.delivered.t_release for s in log]
    assert releases == sorted(releases) and min(s.delivered.delay_s for s in log) >= 3.0
    for s in (teleop.master, teleop.slave):
        s.close()


def test_feedback_comes_back_after_both_delays(mapper) -> None:
    params = DelayParams(jitter_max_s=0.0, jitter_mean_s=0.0, seed=1)  # a constant 3 s each way
    with scene(mapper) as slave:
        teleop = Teleop(None, slave, DelayGenerator(params), DelayGenerator(params), keep=3)
        seen = []
        for c in closing(240, mapper):  # 8 s
            assert teleop.send(c) is None  # no local model: nothing to show at once
            seen += [(c.t, s.seq) for s in teleop.advance(c.t)]
        assert len(teleop.slave_log) == 3  # a live session keeps only its latest steps
        first_t, first_seq = seen[0]
        assert first_seq == 0 and first_t == pytest.approx(6.0, abs=1 / 30 + 1e-9)
        assert all(t - seq / 30.0 == pytest.approx(6.0, abs=1 / 30 + 1e-9) for t, seq in seen)
