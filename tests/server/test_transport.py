"""The plumbing on its own, over messages of its own: the latest-wins slot, decoding, and the pump."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import ClassVar

import anyio
import pytest
from pydantic import ConfigDict, StrictFloat, StrictInt

from handretarget.server.errors import BadMessage, PayloadTooLarge
from handretarget.server.transport import Binary, Decoder, Header, LatestSlot, Message, pump

STRICT = ConfigDict(extra="forbid")


@dataclass(frozen=True, kw_only=True)
class Ping(Message):
    __pydantic_config__ = STRICT
    type: ClassVar[str] = "ping"
    robot: str
    seq: StrictInt | None = None
    t: StrictFloat | None = None


@dataclass(frozen=True, kw_only=True)
class Note(Header):
    __pydantic_config__ = STRICT
    type: ClassVar[str] = "note"
    seq: StrictInt | None = None
    t: StrictFloat | None = None


@dataclass(frozen=True, kw_only=True)
class Blob(Binary):
    type: ClassVar[str] = "blob"
    t: float | None = None


@dataclass(frozen=True, kw_only=True)
class Pong(Message):
    type: ClassVar[str] = "pong"
    seq: int | None = None
    t: float | None = None
    cost: float | None = None
    server_ms: float | None = None
    dropped: int = 0


@dataclass(frozen=True, kw_only=True)
class Oops(Message):
    type: ClassVar[str] = "oops"
    error: dict
    seq: int | None = None


INCOMING = {m.type: m for m in (Ping, Note)}


def decoder(max_bytes: int = 1000, binary=Blob) -> Decoder:
    return Decoder(INCOMING, binary=binary, max_bytes=max_bytes)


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


def test_decoder_types_the_caller_s_messages_and_gives_a_header_to_one_binary_message():
    d = decoder()
    ping = d.decode({"text": json.dumps({"type": "ping", "robot": "r", "seq": 3})})
    assert ping == Ping(robot="r", seq=3)
    assert d.decode({"text": '{"type": "note", "seq": 10, "t": 2}'}) is None
    a, b = d.decode({"bytes": b"x"}), d.decode({"bytes": b"y"})
    assert a == Blob(data=b"x", seq=10, t=2)
    assert b == Blob(data=b"y", seq=11)  # no header: one more than the previous seq
    assert decoder(10).decode({"bytes": b"z"}).seq == 1


@pytest.mark.parametrize(
    ("raw", "error", "text"),
    [
        ({"text": "{"}, BadMessage, "not valid JSON"),
        ({"text": '"ping"'}, BadMessage, "JSON object"),
        ({"text": '{"type": "ping"}'}, BadMessage, "ping message: robot: Field required"),
        ({"text": '{"type": "ping", "robot": "r", "seq": "1"}'}, BadMessage,
         "ping message: seq: Input should be a valid integer"),
        ({"text": '{"type": "ping", "robot": "r", "t": Infinity}'}, BadMessage,
         "t: Input should be a valid number (JSON numbers must be finite"),
        ({"text": '{"type": "ping", "robot": "r", "x": 1}'}, BadMessage, "x: Unexpected keyword argument"),
        ({"text": '{"type": "pong"}'}, BadMessage,
         "type: 'pong' is not one of ['note', 'ping'] (or send a binary blob)"),
        ({"text": '{"type": ["ping"]}'}, BadMessage, "type: ['ping'] is not one of"),
        ({"bytes": b"x" * 1001}, PayloadTooLarge, "blob: 1001 bytes, over the limit of 1000"),
        ({"text": "x" * 1001}, PayloadTooLarge, "over the limit of 1000"),
    ],
)  # fmt: skip
def test_decoder_refuses(raw, error, text):
    with pytest.raises(error) as exc:
        decoder().decode(raw)
    assert text in str(exc.value)


def test_without_a_binary_class_binary_messages_are_refused_and_counted():
    d = decoder(binary=None)
    with pytest.raises(BadMessage, match="binary messages are not taken here"):
        d.decode({"bytes": b"x"})
    assert d.last_seq == 1
    with pytest.raises(BadMessage, match=r"is not one of \['note', 'ping'\]$"):
        d.decode({"text": '{"type": "blob"}'})


def test_encoding_leaves_out_nulls_and_never_sends_nan():
    assert json.loads(Pong(seq=1, dropped=2).to_json()) == {"type": "pong", "seq": 1, "dropped": 2}
    with pytest.raises(ValueError):
        Pong(cost=float("nan")).to_json()


def test_pump_on_its_own_turns_failures_into_error_replies():
    """A bare app around ``pump``: a solver that raises, or answers what JSON cannot hold, costs one error
    reply, not the connection."""
    from starlette.applications import Starlette
    from starlette.routing import WebSocketRoute
    from starlette.testclient import TestClient

    def solve(message, payload):
        if payload == "raise":
            raise RuntimeError("solver broke")
        return Pong(cost=float("nan") if payload == "nan" else 1.0)

    async def endpoint(ws):
        await ws.accept()
        await pump(
            ws,
            incoming=INCOMING,
            prepare=lambda m: m.robot,
            solve=solve,
            on_error=lambda exc: Oops(error={"code": type(exc).__name__, "message": str(exc)}),
            max_bytes=10_000,
        )

    app = Starlette(routes=[WebSocketRoute("/ws", endpoint)])
    with TestClient(app) as client, client.websocket_connect("/ws") as ws:
        replies = []
        for seq, robot in enumerate(("raise", "nan", "ok"), 1):
            ws.send_json({"type": "ping", "seq": seq, "t": seq * 0.5, "robot": robot})
            replies.append(ws.receive_json())
        ws.send_bytes(b"an image")  # no binary class given
        replies.append(ws.receive_json())
    assert [r["type"] for r in replies] == ["oops", "oops", "pong", "oops"]
    assert replies[0]["error"] == {"code": "RuntimeError", "message": "solver broke"} and replies[0]["seq"] == 1
    assert replies[1]["error"]["code"] == "ValueError" and replies[1]["seq"] == 2
    assert replies[2]["cost"] == 1.0 and replies[2]["t"] == 1.5 and replies[2]["server_ms"] >= 0
    assert replies[3]["error"]["code"] == "BadMessage" and replies[3]["seq"] == 4
