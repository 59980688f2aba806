"""Exoskeleton frames over UDP: one datagram a frame, JSON or binary (``handretarget.teleop.exo_relay`` listens for
them and streams the operator's joint angles on; ``handretarget exo`` runs it).

Layouts (one frame per datagram; the fingertips in the order thumb, index, middle; metres, {W}):

- ``json``: UTF-8 ``{"seq": int, "t": float, "poses": [[x, y, z, qw, qx, qy, qz] × 3]}`` (or three 4×4 matrices).
- ``binary``: little-endian ``"HREX"`` (4 bytes) · seq uint32 · t float64 (s) · 3 × 7 float64
  (x, y, z, qw, qx, qy, qz): 184 bytes, ``struct.unpack("<4sId21d", data)``.

A datagram that is neither is counted and dropped (UDP has no one to answer); a valid one that the
reconstruction refuses (not a rigid pose) likewise.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from typing import Literal

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.reconstruct import read_poses

MAGIC = b"HREX"
PACKET = struct.Struct("<4sId21d")


@dataclass(frozen=True)
class ExoFrame:
    seq: int
    t: float
    T_W_EE: np.ndarray  # (3, 4, 4)


def encode_frame(seq: int, t: float, poses: np.ndarray, fmt: Literal["json", "binary"]) -> bytes:
    """(3, 7) x y z qw qx qy qz → one datagram (for senders and tests)."""
    poses = np.asarray(poses, dtype=np.float64)
    if fmt == "json":
        return json.dumps({"seq": seq, "t": t, "poses": poses.tolist()}).encode()
    return PACKET.pack(MAGIC, seq % 2**32, t, *poses.reshape(-1))


def decode_frame(data: bytes) -> ExoFrame:
    """One datagram → the frame; InvalidInput naming what is wrong."""
    if data[:4] == MAGIC:
        if len(data) != PACKET.size:
            raise InvalidInput(f"packet: {len(data)} bytes; an {MAGIC.decode()} frame has {PACKET.size}")
        _, seq, t, *values = PACKET.unpack(data)
        poses = np.array(values).reshape(3, 7)
    else:
        try:
            obj = json.loads(data)
            seq, t, poses = int(obj["seq"]), float(obj["t"]), obj["poses"]
        except (ValueError, KeyError, TypeError, OverflowError, RecursionError) as exc:
            kind = f"neither an {MAGIC.decode()} frame nor JSON with seq, t, poses"
            raise InvalidInput(f"packet: {kind} ({exc})") from None
    if not np.isfinite(t):
        raise InvalidInput("packet: t must be finite")
    T_W_EE, single = read_poses(poses, "packet poses")
    if not single:
        raise InvalidInput("packet: one frame per datagram")
    return ExoFrame(seq, t, T_W_EE[0])
