"""The exoskeleton over UDP: the relay — frames in on one port
(``handretarget.human.exoskeleton.udp_input``'s layouts), the
operator's joint angles out to another address at a steady rate (``handretarget.teleop.udp``'s layouts, the human
hand's 20 joint names), what drives a virtual hand at 200 Hz, or with a mapper the robot's joint commands
(its config's joint names) — and the recorder of a calibration motion.

A datagram that is not a frame, or a frame the reconstruction refuses, is counted in ``dropped`` and logged at
debug level: UDP has no one to answer.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.calibration import TRACKED, arcs_of
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.udp_input import ExoFrame, decode_frame
from handretarget.human.hand_model import JOINT_NAMES
from handretarget.record import HumanInput
from handretarget.retarget.base import Mapper
from handretarget.stream import Stream
from handretarget.teleop.udp import Format, UdpSender

log = logging.getLogger(__name__)
_Listener = TypeVar("_Listener", bound="FrameListener")


class FrameListener:
    """Receives exoskeleton frames on ``listen`` in a thread and hands each valid one to ``on_frame``;
    ``received`` and ``dropped`` count them."""

    def __init__(self, listen: tuple[str, int], on_frame: Callable[[ExoFrame], None]):
        self.received = self.dropped = 0
        self._on_frame = on_frame
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind(listen)
        self._socket.settimeout(0.1)
        self.address = self._socket.getsockname()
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
                self._on_frame(decode_frame(data))
            except InvalidInput as exc:
                self.dropped += 1
                log.debug("exoskeleton datagram dropped: %s", exc)
                continue
            except Exception:  # a bug must not silence the stream: count it, say it, go on listening
                self.dropped += 1
                log.exception("exoskeleton datagram failed")
                continue
            self.received += 1

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self._socket.close()

    def __enter__(self: _Listener) -> _Listener:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class UdpRelay(FrameListener):
    """Listens on ``listen`` for exoskeleton frames and sends to ``out`` at ``rate_hz`` the operator's joint
    angles, or with ``mapper`` its streamed robot commands (one session for the stream)."""

    def __init__(self, reconstructor: Reconstructor, listen: tuple[str, int], out: tuple[str, int],
                 rate_hz: float = 200.0, fmt: Format = "json", mapper: Mapper | None = None):  # fmt: skip
        self.reconstructor = reconstructor
        self._stream = None if mapper is None else Stream.of(mapper, label="exoskeleton relay", clock=time.monotonic)
        self._robot = None if mapper is None else mapper.config.name
        names = list(JOINT_NAMES) if mapper is None else mapper.joint_names
        self._sender = UdpSender(names, out[0], out[1], rate_hz, fmt)
        try:
            super().__init__(listen, self._relay)
        except BaseException:  # the port is taken: the sender's thread must not outlive the refusal
            self._sender.close()
            raise

    def _relay(self, frame: ExoFrame) -> None:
        if self._stream is None or self._robot is None:
            q = self.reconstructor.joint_angles(frame.T_W_EE).joint_angles[0]
        else:  # the filter without a clock, as the relay always ran it; the datagram's own t goes out with q
            human = HumanInput(kind="exo_poses", values=frame.T_W_EE, frame="world")
            q = self._stream.solve(self._robot, self.reconstructor.state(frame.T_W_EE), human=human,
                                   seq=frame.seq).qpos  # fmt: skip
        self._sender.update(frame.seq, frame.t, q)

    def close(self) -> None:
        super().close()
        self._sender.close()
        if self._stream is not None:
            self._stream.close()


class SweepRecorder(FrameListener):
    """Records the frames of a calibration motion: ``arcs()`` gives each tracked finger's tip positions, in the
    order they arrived, as ``calibrate`` takes them."""

    def __init__(self, listen: tuple[str, int]):
        self.frames: list[np.ndarray] = []  # (3, 4, 4) each
        super().__init__(listen, lambda frame: self.frames.append(frame.T_W_EE))

    def arcs(self) -> dict[str, np.ndarray]:
        return arcs_of(np.array(self.frames).reshape(-1, len(TRACKED), 4, 4))
