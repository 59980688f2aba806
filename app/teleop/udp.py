"""A UDP joint-command output: the latest command, sent at a steady rate to one address.

Hardware drivers want a steady stream, not one packet per camera frame: a background thread sends the newest
command every 1/rate seconds (default 200 Hz), repeating it until a newer one arrives (latest wins, no queue).

Packet layouts (one datagram each):

- ``json``: UTF-8 ``{"seq": int, "t": float, "joint_names": [str], "qpos": [float]}``.
- ``binary``: little-endian ``"HRJQ"`` (4 bytes) · seq uint32 · t float64 (s) · n uint16 · n × float64 qpos
  (rad, ``joint_names`` order); 18 + 8n bytes: ``struct.unpack("<4sIdH", data[:18])``, then
  ``struct.unpack(f"<{n}d", data[18:])``.
"""

from __future__ import annotations

import json
import logging
import socket
import struct
import threading
import time
from typing import Literal

import numpy as np

from handretarget.errors import InvalidInput

log = logging.getLogger(__name__)

MAGIC = b"HRJQ"
HEADER = struct.Struct("<4sIdH")
Format = Literal["json", "binary"]


def encode(seq: int, t: float, joint_names: list[str], qpos: np.ndarray, fmt: Format) -> bytes:
    q = [float(x) for x in qpos]
    if fmt == "json":
        return json.dumps({"seq": seq, "t": t, "joint_names": joint_names, "qpos": q}, separators=(",", ":")).encode()
    return HEADER.pack(MAGIC, seq % 2**32, t, len(q)) + struct.pack(f"<{len(q)}d", *q)


def decode_binary(data: bytes) -> tuple[int, float, np.ndarray]:
    """(seq, t, qpos) from a binary packet; InvalidInput if it is not one."""
    if len(data) < HEADER.size:
        raise InvalidInput(f"packet: {len(data)} bytes, shorter than the {HEADER.size}-byte header")
    magic, seq, t, n = HEADER.unpack(data[: HEADER.size])
    if magic != MAGIC or len(data) != HEADER.size + 8 * n:
        raise InvalidInput(f"packet: not a {MAGIC.decode()} packet of {n} joints ({len(data)} bytes)")
    return seq, t, np.array(struct.unpack(f"<{n}d", data[HEADER.size :]))


class UdpSender:
    """``update`` from any thread; ``close`` (or the context) stops the thread and the socket."""

    def __init__(self, joint_names: list[str], host: str = "127.0.0.1", port: int = 9870, rate_hz: float = 200.0,
                 fmt: Format = "json"):  # fmt: skip
        if fmt not in ("json", "binary"):
            raise InvalidInput(f"udp format: {fmt!r} is not one of ['json', 'binary']")
        if not (np.isfinite(rate_hz) and 0 < rate_hz <= 10_000):
            raise InvalidInput(f"udp rate: {rate_hz!r} Hz; expected 0 < rate ≤ 10000")
        if not 0 < port < 65536:
            raise InvalidInput(f"udp port: {port!r}; expected 1–65535")
        self.joint_names, self.address, self.period, self.fmt = list(joint_names), (host, port), 1.0 / rate_hz, fmt
        self.sent = 0
        self._latest: bytes | None = None
        self._fresh = False  # an update not sent yet
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._thread = threading.Thread(target=self._run, name="handretarget-udp", daemon=True)
        self._thread.start()

    def update(self, seq: int, t: float, qpos: np.ndarray) -> None:
        if len(qpos) != len(self.joint_names) or not np.isfinite(qpos).all():
            raise InvalidInput(f"qpos: expected {len(self.joint_names)} finite values, got {np.asarray(qpos)!r}")
        packet = encode(seq, t, self.joint_names, qpos, self.fmt)
        with self._lock:
            self._latest, self._fresh = packet, True

    def _send(self, packet: bytes) -> None:
        try:
            self._socket.sendto(packet, self.address)
            self.sent += 1
        except OSError as exc:  # nobody listening is fine for UDP; a bad address is logged once a while
            log.debug("udp send to %s failed: %s", self.address, exc)

    def _run(self) -> None:
        next_at = time.perf_counter()
        while not self._stop.is_set():
            with self._lock:
                packet, self._fresh = self._latest, False
            if packet is not None:
                self._send(packet)
            next_at += self.period
            now = time.perf_counter()
            if next_at < now - self.period:  # fell behind (a stall): start the beat again, no burst to catch up
                next_at = now
            self._stop.wait(max(0.0, next_at - now))

    def close(self) -> None:
        """Stop the beat; a command given since its last send goes out once more, so the robot gets the last one."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        if self._fresh and self._latest is not None:
            self._send(self._latest)
        self._socket.close()

    def __enter__(self) -> UdpSender:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
