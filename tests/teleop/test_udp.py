"""The UDP joint-command output: both layouts decode to what was sent; the newest command wins; refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.teleop.udp import UdpSender, decode_binary, encode

NAMES = [f"j{i}" for i in range(9)]


def test_binary_layout_round_trips() -> None:
    q = np.linspace(-1.0, 1.0, 9)
    data = encode(7, 1.25, NAMES, q, "binary")
    assert len(data) == 18 + 8 * 9 and data[:4] == b"HRJQ"
    seq, t, back = decode_binary(data)
    assert (seq, t) == (7, 1.25)
    np.testing.assert_array_equal(back, q)
    with pytest.raises(InvalidInput, match="not a HRJQ packet"):
        decode_binary(b"XXXX" + data[4:])
    with pytest.raises(InvalidInput, match="shorter"):
        decode_binary(data[:10])


@pytest.mark.parametrize("fmt", ["json", "binary"])
def test_sender_streams_the_latest_command(listener, fmt: str) -> None:
    port = listener.getsockname()[1]
    with UdpSender(NAMES, port=port, rate_hz=200.0, fmt=fmt) as sender:
        sender.update(1, 0.5, np.zeros(9))
        sender.update(2, 0.6, np.full(9, 0.25))  # before the thread sent the first: the newest wins
        got = []
        while len(got) < 3:
            data = listener.recv(4096)
            if fmt == "json":
                body = json.loads(data)
                got.append((body["seq"], body["t"], np.array(body["qpos"])))
                assert body["joint_names"] == NAMES
            else:
                got.append(decode_binary(data))
    seqs = [g[0] for g in got]
    assert set(seqs) <= {1, 2} and seqs[-1] == 2  # repeated at the rate until a newer one comes
    np.testing.assert_array_equal(got[-1][2], np.full(9, 0.25))
    assert sender.sent >= 3


def test_closing_sends_a_command_the_beat_has_not_sent_yet(listener) -> None:
    """A last command given just before close still reaches the robot: here the beat (one per 10 s) has sent
    nothing since it started."""
    port = listener.getsockname()[1]
    with UdpSender(NAMES, port=port, rate_hz=0.1, fmt="binary") as sender:
        sender.update(7, 0.25, np.full(9, 0.5))
    seq, t, q = decode_binary(listener.recv(4096))
    assert (seq, t, sender.sent) == (7, 0.25, 1)
    np.testing.assert_array_equal(q, np.full(9, 0.5))


def test_bad_settings_and_commands_are_refused(listener) -> None:
    with pytest.raises(InvalidInput, match="udp format"):
        UdpSender(NAMES, fmt="xml")
    with pytest.raises(InvalidInput, match="udp rate"):
        UdpSender(NAMES, rate_hz=0.0)
    with (
        UdpSender(NAMES, port=listener.getsockname()[1]) as sender,
        pytest.raises(InvalidInput, match="qpos: expected"),
    ):
        sender.update(1, 0.0, np.full(9, np.nan))
