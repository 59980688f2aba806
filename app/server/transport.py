"""WebSocket plumbing: typed messages with a ``type`` tag, a one-slot latest-wins buffer, and the pump.

Nothing here knows what a message means. The pump receives, decodes and hands each message to the caller's
``prepare`` (cheap checks, on the event loop), keeps only the newest prepared one in a one-slot buffer, and
runs the caller's ``solve`` on it in a worker thread; a message overwritten before it was solved is counted
as dropped, so a slow solver never builds a queue. The pump stamps every reply with the message's ``seq``
and ``t``, the server-side latency and the drop count.

Wire format (JSON text messages, every one an object with a ``type``):

- client → server: ``keypoints``, and ``frame``: an optional header giving ``seq``/``t``/``robot`` to the
  binary message that follows it. A binary message is one encoded image; without a header its ``seq`` is
  one more than the previous message's (1 for the first), so a camera that sends only images reads 1, 2, ...
  ``teleop`` (``/v1/teleop`` only): keypoints or glove values, a base offset.
- server → client: ``result``, ``teleop_state`` and ``error``.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, fields, replace
from typing import Annotated, Any, ClassVar, Generic, TypeVar

import anyio
from pydantic import ConfigDict, Strict, TypeAdapter, ValidationError
from starlette.websockets import WebSocket

from app.server.errors import BadMessage, PayloadTooLarge, summarise

T = TypeVar("T")
_STRICT = ConfigDict(extra="forbid")  # and strict fields: no "1" for 1, no true for 1.0
_Float = Annotated[float, Strict()]
_Int = Annotated[int, Strict()]
_Str = Annotated[str, Strict()]


@dataclass(frozen=True, kw_only=True)
class Message:
    type: ClassVar[str]
    _keep_null: ClassVar[frozenset[str]] = frozenset()  # fields sent as null rather than left out

    def to_json(self) -> str:
        body = {"type": self.type}
        for f in fields(self):  # shallow: values are already JSON types (asdict's deep copy cost 0.5 ms)
            v = getattr(self, f.name)
            if v is not None or f.name in self._keep_null:
                body[f.name] = v
        return json.dumps(body, allow_nan=False, separators=(",", ":"))


# ---- client → server --------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class KeypointsMessage(Message):
    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "keypoints"
    keypoints: list[list[_Float]] | list[list[list[_Float]]]
    seq: _Int | None = None
    t: _Float | None = None
    robot: _Str | None = None
    frame: _Str | None = None
    landmarks: _Str | None = None
    image_size: list[_Int] | None = None


@dataclass(frozen=True, kw_only=True)
class FrameHeader(Message):
    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "frame"
    seq: _Int | None = None
    t: _Float | None = None
    robot: _Str | None = None


@dataclass(frozen=True, kw_only=True)
class ImageMessage(Message):
    """A binary message (never JSON): the encoded image and what its header, if any, said."""

    type: ClassVar[str] = "image"
    data: bytes
    seq: int
    t: float | None = None
    robot: str | None = None


@dataclass(frozen=True, kw_only=True)
class TeleopCommandMessage(Message):
    """``/v1/teleop``: one hand, as keypoints or as raw glove values, and where to move the hand's base."""

    __pydantic_config__ = _STRICT
    type: ClassVar[str] = "teleop"
    keypoints: list[list[_Float]] | None = None
    glove: list[_Float] | None = None
    frame: _Str | None = None
    base: list[_Float] | None = None
    seq: _Int | None = None
    t: _Float | None = None


INCOMING: dict[str, type[Message]] = {m.type: m for m in (KeypointsMessage, FrameHeader, TeleopCommandMessage)}
_ADAPTERS = {name: TypeAdapter(cls) for name, cls in INCOMING.items()}


# ---- server → client --------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class ResultMessage(Message):
    type: ClassVar[str] = "result"
    seq: int | None = None
    t: float | None = None
    robot: str | None = None
    joint_names: list[str] | None = None
    qpos: list[float] | None = None
    cost: float | None = None
    converged: bool | None = None
    iterations: int | None = None
    server_ms: float | None = None  # receipt of the message → reply ready
    dropped: int = 0  # messages on this connection overwritten before they were solved, so far


@dataclass(frozen=True, kw_only=True)
class FrameResultMessage(ResultMessage):
    _keep_null: ClassVar[frozenset[str]] = frozenset({"hand"})
    hand: dict | None = None  # None: no hand in the image, and ``reason`` says so
    reason: str | None = None


@dataclass(frozen=True, kw_only=True)
class TeleopStateMessage(Message):
    """``/v1/teleop``'s answer: the command, the predictive display's state, the remote hand's state as
    executed by now, and the remote state that has come back to the operator (each null when none yet)."""

    type: ClassVar[str] = "teleop_state"
    _keep_null: ClassVar[frozenset[str]] = frozenset({"master", "slave", "feedback"})
    seq: int | None = None
    t: float | None = None
    robot: str | None = None
    joint_names: list[str] | None = None
    qpos: list[float] | None = None
    master: dict | None = None
    slave: dict | None = None
    feedback: dict | None = None
    in_flight: int = 0
    clock_s: float | None = None  # the session's clock at this command (the client's t, or server seconds)
    server_ms: float | None = None
    dropped: int = 0


@dataclass(frozen=True, kw_only=True)
class ErrorMessage(Message):
    type: ClassVar[str] = "error"
    error: dict = field(default_factory=dict)  # {"code", "message"}, as the HTTP error body
    seq: int | None = None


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


class Decoder:
    """Raw ASGI WebSocket messages → typed messages; remembers a ``frame`` header for the next image."""

    def __init__(self, max_bytes: int):
        self.max_bytes = max_bytes
        self.last_seq: int | None = None  # of the message being decoded, for an error reply
        self._previous_seq = 0  # the last seq a message carried or was given
        self._header: FrameHeader | None = None

    def decode(self, raw: Mapping) -> Message | None:
        """A message to prepare, or None for a header (it waits for its image)."""
        self.last_seq = None
        data, text = raw.get("bytes"), raw.get("text")
        if data is not None:
            header, self._header = self._header, None
            seq = header.seq if header is not None and header.seq is not None else self._previous_seq + 1
            self.last_seq = self._previous_seq = seq
            if len(data) > self.max_bytes:
                raise PayloadTooLarge(f"image: {len(data)} bytes, over the limit of {self.max_bytes}")
            return ImageMessage(
                data=data,
                seq=seq,
                t=None if header is None else header.t,
                robot=None if header is None else header.robot,
            )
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
        if kind not in INCOMING:
            raise BadMessage(f"type: {kind!r} is not one of {sorted(INCOMING)} (or send a binary image)")
        try:
            message = _ADAPTERS[kind].validate_python(obj)
        except ValidationError as exc:
            errors = exc.errors()
            nonfinite = any(isinstance(e.get("input"), NonFinite) for e in errors)
            hint = " (JSON numbers must be finite: no NaN, Infinity or 1e999)" if nonfinite else ""
            raise BadMessage(f"{kind} message: {summarise(errors)}{hint}") from None
        if isinstance(message, FrameHeader):
            self._header = message
            return None
        if message.seq is not None:
            self._previous_seq = message.seq
        return message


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
class _Pending:
    message: Message
    payload: Any
    received_at: float  # time.perf_counter()


def _stamp(reply: Message, message: Message | None, seq: int | None, received_at: float, dropped: int) -> Message:
    values = {
        "seq": getattr(message, "seq", seq),
        "t": getattr(message, "t", None),
        "server_ms": round((time.perf_counter() - received_at) * 1e3, 3),
        "dropped": dropped,
    }
    names = {f.name for f in fields(reply)}
    return replace(reply, **{k: v for k, v in values.items() if k in names})


_SOLVERS = ThreadPoolExecutor(thread_name_prefix="handretarget-solve")


async def _in_worker(fn: Callable[..., T], *args: Any) -> T:
    """``fn(*args)`` in a worker thread. asyncio's executor hop costs ~0.1 ms where anyio.to_thread's costs
    ~0.3 ms (measured on this 2-core machine), and a stream pays it on every frame. Shielded like
    anyio.to_thread: a cancelled connection waits for its solve to end before it releases its state."""
    with anyio.CancelScope(shield=True):
        return await asyncio.get_running_loop().run_in_executor(_SOLVERS, fn, *args)


async def pump(
    websocket: WebSocket,
    *,
    prepare: Callable[[Message], Any],
    solve: Callable[[Message, Any], Message],
    on_error: Callable[[BaseException], Message],
    max_bytes: int,
) -> None:
    """Serve an accepted WebSocket until the client leaves.

    ``prepare(message) -> payload`` runs on the event loop and must be cheap; ``solve(message, payload) ->
    reply`` runs in a worker thread, one at a time, on the newest prepared message. An exception from
    either becomes ``on_error(exc)`` sent back, and the connection stays open.
    """
    slot: LatestSlot[_Pending] = LatestSlot()
    decoder = Decoder(max_bytes)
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
