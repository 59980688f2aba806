"""The exoskeleton's UDP relay: frames in on one port (``app.human.exoskeleton.udp_input``'s layouts), the
operator's joint angles out to another address at a steady rate (``app.teleop.udp``'s layouts, the human
hand's 20 joint names): what drives a virtual hand at 200 Hz.

A datagram that is not a frame, or a frame the reconstruction refuses, is counted in ``dropped`` and logged at
debug level: UDP has no one to answer.
"""

from __future__ import annotations

import logging
import socket
import threading

from app.errors import InvalidInput
from app.human.exoskeleton.reconstruct import Reconstructor
from app.human.exoskeleton.udp_input import decode_frame
from app.human.hand_model import JOINT_NAMES
from app.teleop.udp import Format, UdpSender

log = logging.getLogger(__name__)


class UdpRelay:
    """Listens on ``listen`` for exoskeleton frames and sends the joint angles to ``out`` at ``rate_hz``."""

    def __init__(self, reconstructor: Reconstructor, listen: tuple[str, int], out: tuple[str, int],
                 rate_hz: float = 200.0, fmt: Format = "json"):  # fmt: skip
        self.reconstructor = reconstructor
        self.received = self.dropped = 0
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind(listen)
        self._socket.settimeout(0.1)
        self.address = self._socket.getsockname()
        self._sender = UdpSender(list(JOINT_NAMES), out[0], out[1], rate_hz, fmt)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="handretarget-exo-udp", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = self._socket.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            try:
                frame = decode_frame(data)
                q = self.reconstructor.joint_angles(frame.T_W_EE).joint_angles[0]
            except InvalidInput as exc:
                self.dropped += 1
                log.debug("exoskeleton datagram dropped: %s", exc)
                continue
            self.received += 1
            self._sender.update(frame.seq, frame.t, q)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self._socket.close()
        self._sender.close()

    def __enter__(self) -> UdpRelay:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
