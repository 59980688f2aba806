"""WebSocket plumbing: typed messages with a ``type`` tag, decoding, a one-slot latest-wins buffer, the pump.

Nothing here knows what a message means, nor which messages there are: the caller names them
(``handretarget.server.messages``). The pump receives, decodes and hands each message to the caller's ``prepare``
(cheap checks, on the event loop), keeps only the newest prepared one in a one-slot buffer, and runs the
caller's ``solve`` on it in a worker thread; a message overwritten before it was solved is counted as
dropped, so a slow solver never builds a queue. The pump stamps every reply with the message's ``seq`` and
``t``, the server-side latency and the drop count.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, fields, is_dataclass, replace
from typing import Any, ClassVar, Generic, TypeVar

import anyio
from pydantic import TypeAdapter, ValidationError
from starlette.websockets import WebSocket

from handretarget.server.errors import BadMessage, PayloadTooLarge, message_error

T = TypeVar("T")
P = TypeVar("P")  # what a route's ``prepare`` hands its ``solve``


@dataclass(frozen=True, kw_only=True)
class Message:
    type: ClassVar[str]
    _keep_null: ClassVar[frozenset[str]] = frozenset()  # fields sent as null rather than left out

    def to_json(self) -> str:
        body: dict[str, Any] = {"type": self.type}
        for f in fields(self):  # shallow, unlike asdict: the values are JSON types, or a dataclass of them
            v = getattr(self, f.name)
            if v is not None or f.name in self._keep_null:
                body[f.name] = asdict(v) if is_dataclass(v) and not isinstance(v, type) else v
        return json.dumps(body, allow_nan=False, separators=(",", ":"))


@dataclass(frozen=True, kw_only=True)
class Incoming(Message):
    """A client's message: its ``seq`` and ``t`` (a subclass gives them their wire types) are echoed in the
    reply to it."""

    seq: int | None = None
    t: float | None = None


@dataclass(frozen=True, kw_only=True)
class Header(Incoming):
    """A text message that only describes the binary message after it: it gets no reply of its own, and its
    fields (``seq`` among them) go to that one binary message."""


@dataclass(frozen=True, kw_only=True)
class Binary(Incoming):
    """A binary message (never JSON); a subclass adds the fields its header may give."""

    data: bytes
    seq: int | None = None  # always set: from its header, or one more than the previous message's


# ---- decoding ---------------------------------------------------------------------------------------------


class NonFinite:
    """What ``loads`` puts where the text had NaN, Infinity or a float that overflows (1e999): it fails any
    typed field, so the error names the field, and the rest of the message (its ``seq``) still reads."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _float(text: str) -> float | NonFinite:
    value = float(text)
    return value if math.isfinite(value) else NonFinite(text)


def loads(text: str | bytes) -> Any:
    """JSON as Python reads it, except that non-finite numbers become ``NonFinite`` markers."""
    try:
        return json.loads(text, parse_constant=NonFinite, parse_float=_float)
    except (ValueError, RecursionError) as exc:
        raise BadMessage(f"message: not valid JSON ({exc})") from None


_ADAPTERS: dict[type[Incoming], TypeAdapter[Incoming]] = {}


def _adapter(cls: type[Incoming]) -> TypeAdapter[Incoming]:
    """Built once per class, not per connection (a dict, not functools.cache: mypy takes a class whose
    instances hash, as a frozen dataclass's do, for an unhashable key)."""
    if cls not in _ADAPTERS:
        _ADAPTERS[cls] = TypeAdapter(cls)
    return _ADAPTERS[cls]


class Decoder:
    """Raw ASGI WebSocket messages → typed messages; remembers a header for the next binary message.

    ``incoming`` maps each text message's ``type`` to its class, validated by pydantic (strictness is the
    class's own config); ``binary`` is the class of a binary message, None to refuse them.
    """

    def __init__(self, incoming: Mapping[str, type[Incoming]], *, binary: type[Binary] | None, max_bytes: int):
        self.incoming, self.binary, self.max_bytes = incoming, binary, max_bytes
        self.last_seq: int | None = None  # of the message being decoded, for an error reply
        self._previous_seq = 0  # the last seq a message carried or was given
        self._header: Header | None = None

    def decode(self, raw: Mapping) -> Incoming | None:
        """A message to prepare, or None for a header (it waits for its binary message)."""
        self.last_seq = None
        data, text = raw.get("bytes"), raw.get("text")
        if data is not None:
            return self._binary(data)
        if text is None:
            raise BadMessage("message: neither text nor binary")
        if len(text) > self.max_bytes:
            raise PayloadTooLarge(f"message: {len(text)} characters, over the limit of {self.max_bytes}")
        obj = loads(text)
        if not isinstance(obj, dict):
            raise BadMessage("message: expected a JSON object with a 'type'")
        seq = obj.get("seq")
        self.last_seq = seq if isinstance(seq, int) and not isinstance(seq, bool) else None
        kind = obj.pop("type", None)
        if not isinstance(kind, str) or kind not in self.incoming:
            binary = "" if self.binary is None else f" (or send a binary {self.binary.type})"
            raise BadMessage(f"type: {kind!r} is not one of {sorted(self.incoming)}{binary}")
        try:
            message = _adapter(self.incoming[kind]).validate_python(obj)
        except ValidationError as exc:
            errors = exc.errors()
            nonfinite = any(isinstance(e.get("input"), NonFinite) for e in errors)
            hint = " (JSON numbers must be finite: no NaN, Infinity or 1e999)" if nonfinite else ""
            raise message_error(kind, errors, hint) from None
        if isinstance(message, Header):
            self._header = message
            return None
        if message.seq is not None:
            self._previous_seq = message.seq
        return message

    def _binary(self, data: bytes) -> Binary:
        """Without a header's ``seq``, one more than the previous message's (1 for the first), so a camera
        that sends only images reads 1, 2, ..."""
        header, self._header = self._header, None
        given = {} if header is None else {f.name: getattr(header, f.name) for f in fields(header)}
        seq = given.pop("seq", None)
        self.last_seq = self._previous_seq = self._previous_seq + 1 if seq is None else seq
        if self.binary is None:
            raise BadMessage("message: binary messages are not taken here; send JSON text")
        if len(data) > self.max_bytes:
            raise PayloadTooLarge(f"{self.binary.type}: {len(data)} bytes, over the limit of {self.max_bytes}")
        return self.binary(data=data, seq=self.last_seq, **given)


# ---- latest wins ------------------------------------------------------------------------------------------


class LatestSlot(Generic[T]):
    """A one-slot buffer: ``put`` overwrites an item not yet taken (and counts it in ``dropped``)."""

    def __init__(self) -> None:
        self._item: T | None = None
        self._event = anyio.Event()
        self.closed = False
        self.dropped = 0

    def put(self, item: T) -> None:
        if self.closed:
            return
        if self._item is not None:
            self.dropped += 1
        self._item = item
        self._event.set()

    async def take(self) -> T | None:
        """The newest item, waiting for one; None once closed (a pending item is then discarded)."""
        while self._item is None:
            if self.closed:
                return None
            self._event = anyio.Event()
            await self._event.wait()
        item, self._item = self._item, None
        return item

    def close(self) -> None:
        self.closed = True
        self._item = None
        self._event.set()


@dataclass(frozen=True)
class _Pending(Generic[P]):
    message: Incoming
    payload: P
    received_at: float  # time.perf_counter()


def _stamp(reply: Message, message: Incoming | None, seq: int | None, received_at: float, dropped: int) -> Message:
    values = {
        "seq": seq if message is None else message.seq,
        "t": None if message is None else message.t,
        "server_ms": round((time.perf_counter() - received_at) * 1e3, 3),
        "dropped": dropped,
    }
    names = {f.name for f in fields(reply)}
    return replace(reply, **{k: v for k, v in values.items() if k in names})


_SOLVERS = ThreadPoolExecutor(thread_name_prefix="handretarget-solve")


async def _in_worker(fn: Callable[..., T], *args: Any) -> T:
    """``fn(*args)`` in a worker thread: asyncio's executor hop is cheaper than anyio.to_thread's, and a
    stream pays it on every frame. Shielded like anyio.to_thread: a cancelled connection waits for its solve
    to end before it releases its state."""
    with anyio.CancelScope(shield=True):  # shielded, it is never cancelled: the result is always set
        result = await asyncio.get_running_loop().run_in_executor(_SOLVERS, fn, *args)
    return result


async def pump(
    websocket: WebSocket,
    *,
    incoming: Mapping[str, type[Incoming]],
    binary: type[Binary] | None = None,
    prepare: Callable[[Message], P],
    solve: Callable[[Message, P], Message],
    on_error: Callable[[BaseException], Message],
    max_bytes: int,
) -> None:
    """Serve an accepted WebSocket until the client leaves; ``incoming`` and ``binary`` as ``Decoder``'s.

    ``prepare(message) -> payload`` runs on the event loop and must be cheap; ``solve(message, payload) ->
    reply`` runs in a worker thread, one at a time, on the newest prepared message. An exception from
    either becomes ``on_error(exc)`` sent back, and the connection stays open.
    """
    slot: LatestSlot[_Pending[P]] = LatestSlot()
    decoder = Decoder(incoming, binary=binary, max_bytes=max_bytes)
    send_lock = anyio.Lock()

    async def send(text: str) -> None:
        async with send_lock:
            await websocket.send_text(text)

    async def solve_loop() -> None:
        while (p := await slot.take()) is not None:
            try:
                reply = await _in_worker(solve, p.message, p.payload)
                text = _stamp(reply, p.message, None, p.received_at, slot.dropped).to_json()
            except Exception as exc:  # to_json too: a reply that cannot be sent as JSON is an error reply
                text = _stamp(on_error(exc), p.message, None, p.received_at, slot.dropped).to_json()
            try:
                await send(text)
            except Exception:
                if slot.closed:  # the client left while we solved
                    return
                raise

    async with anyio.create_task_group() as tg:
        tg.start_soon(solve_loop)
        try:
            while True:
                raw = await websocket.receive()
                if raw["type"] == "websocket.disconnect":
                    return
                received_at = time.perf_counter()
                try:
                    message = decoder.decode(raw)
                    if message is None:
                        continue
                    payload = prepare(message)
                except Exception as exc:
                    try:
                        await send(_stamp(on_error(exc), None, decoder.last_seq, received_at, slot.dropped).to_json())
                    except Exception:  # the connection is gone: nothing left to tell
                        return
                    continue
                slot.put(_Pending(message, payload, received_at))
        finally:
            slot.close()
