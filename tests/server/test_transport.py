"""The plumbing on its own: the latest-wins slot, decoding, and message encoding."""

from __future__ import annotations

import json

import anyio
import pytest

from app.server.errors import BadMessage, PayloadTooLarge
from app.server.transport import (
    Decoder,
    ErrorMessage,
    FrameResultMessage,
    ImageMessage,
    KeypointsMessage,
    LatestSlot,
    ResultMessage,
)


def test_slot_keeps_the_newest_and_counts_the_overwritten():
    async def scenario():
        slot: LatestSlot[int] = LatestSlot()
        for i in range(5):
            slot.put(i)
        first = await slot.take()
        slot.put(5)
        second = await slot.take()
        got = []

        async def taker():
            got.append(await slot.take())

        async with anyio.create_task_group() as tg:
            tg.start_soon(taker)
            await anyio.sleep(0.01)
            slot.put(6)  # wakes the waiting taker
        slot.put(7)
        slot.close()  # a pending item is discarded, not counted
        return first, second, got, slot.dropped, await slot.take()

    assert anyio.run(scenario) == (4, 5, [6], 4, None)


def test_decoder_types_messages_and_applies_a_header_to_one_image():
    d = Decoder(max_bytes=1000)
    kp = d.decode({"text": json.dumps({"type": "keypoints", "keypoints": [[0, 0, 1.5]], "seq": 3, "robot": "r"})})
    assert isinstance(kp, KeypointsMessage) and kp.keypoints == [[0, 0, 1.5]] and kp.seq == 3 and kp.robot == "r"
    assert d.decode({"text": '{"type": "frame", "seq": 10, "t": 2}'}) is None
    a, b = d.decode({"bytes": b"x"}), d.decode({"bytes": b"y"})
    assert isinstance(a, ImageMessage) and (a.seq, a.t, a.data) == (10, 2, b"x")
    assert (b.seq, b.t) == (11, None)  # no header: one more than the previous seq
    assert Decoder(max_bytes=10).decode({"bytes": b"z"}).seq == 1


@pytest.mark.parametrize(
    ("raw", "error", "text"),
    [
        ({"text": "{"}, BadMessage, "not valid JSON"),
        ({"text": '"keypoints"'}, BadMessage, "JSON object"),
        ({"text": '{"type": "keypoints"}'}, BadMessage, "keypoints: Field required"),
        ({"text": '{"type": "keypoints", "keypoints": [[1, 2, 3]], "seq": true}'}, BadMessage, "seq"),
        ({"text": '{"type": "keypoints", "keypoints": [[1, 2, "3"]]}'}, BadMessage, "valid number"),
        ({"text": '{"type": "keypoints", "keypoints": [[1, 2, Infinity]]}'}, BadMessage, "must be finite"),
        ({"text": '{"type": "result"}'}, BadMessage, "is not one of ['frame', 'keypoints', 'teleop']"),
        ({"bytes": b"x" * 1001}, PayloadTooLarge, "over the limit of 1000"),
        ({"text": "x" * 1001}, PayloadTooLarge, "over the limit of 1000"),
    ],
)
def test_decoder_refuses(raw, error, text):
    with pytest.raises(error) as exc:
        Decoder(max_bytes=1000).decode(raw)
    assert text in str(exc.value)


def test_encoding_leaves_out_nulls_but_keeps_hand():
    r = json.loads(ResultMessage(seq=1, qpos=[0.5], dropped=2).to_json())
    assert r == {"type": "result", "seq": 1, "qpos": [0.5], "dropped": 2}
    f = json.loads(FrameResultMessage(seq=2, reason="no hand detected").to_json())
    assert f == {"type": "result", "seq": 2, "dropped": 0, "hand": None, "reason": "no hand detected"}
    e = json.loads(ErrorMessage(error={"code": "c", "message": "m"}).to_json())
    assert e == {"type": "error", "error": {"code": "c", "message": "m"}}
    with pytest.raises(ValueError):
        ResultMessage(cost=float("nan")).to_json()  # never NaN on the wire


def test_pump_on_its_own_turns_failures_into_error_replies():
    """A bare app around ``pump``: a solver that raises, or answers what JSON cannot hold, costs one error
    reply, not the connection."""
    from starlette.applications import Starlette
    from starlette.routing import WebSocketRoute
    from starlette.testclient import TestClient

    from app.server.transport import pump

    def solve(message, payload):
        if payload == "raise":
            raise RuntimeError("solver broke")
        return ResultMessage(cost=float("nan") if payload == "nan" else 1.0)

    async def endpoint(ws):
        await ws.accept()
        await pump(
            ws,
            prepare=lambda m: m.robot,
            solve=solve,
            on_error=lambda exc: ErrorMessage(error={"code": type(exc).__name__, "message": str(exc)}),
            max_bytes=10_000,
        )

    app = Starlette(routes=[WebSocketRoute("/ws", endpoint)])
    with TestClient(app) as client, client.websocket_connect("/ws") as ws:
        replies = []
        for seq, robot in enumerate(("raise", "nan", "ok"), 1):
            ws.send_json({"type": "keypoints", "keypoints": [[0, 0, 0]], "seq": seq, "t": seq * 0.5, "robot": robot})
            replies.append(ws.receive_json())
    assert [r["type"] for r in replies] == ["error", "error", "result"]
    assert replies[0]["error"] == {"code": "RuntimeError", "message": "solver broke"} and replies[0]["seq"] == 1
    assert replies[1]["error"]["code"] == "ValueError" and replies[1]["seq"] == 2
    assert replies[2]["cost"] == 1.0 and replies[2]["t"] == 1.5 and replies[2]["server_ms"] >= 0
