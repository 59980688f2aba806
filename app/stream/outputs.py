"""Where a stream's frames go: an ``Output`` takes the frame records just solved (the recording, the viewer),
a ``CommandOutput`` the command itself (UDP to the robot). A stream builds records only if an output takes
them, so a command-only stream never encodes an image."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from handretarget.record import FrameRecord, RecordingWriter

if TYPE_CHECKING:
    from handretarget.stream.stream import Stream
    from handretarget.viewer.live import LiveViewer  # imports viser: only a stream with a viewer loads it


class Output(Protocol):
    def publish(self, robot: str, records: list[FrameRecord]) -> None:
        """Records of frames just solved for ``robot``, in order; an output that must not lose one writes them
        before returning (or raises), one that shows them returns at once."""


class CommandOutput(Protocol):
    def update(self, seq: int, t: float, qpos: np.ndarray) -> None:
        """The newest command (``handretarget.teleop.udp.UdpSender`` repeats it at its own rate)."""


class Shown:
    """The browser viewer as an output: the newest frame, under the stream's name."""

    def __init__(self, viewer: LiveViewer, label: str):
        self.viewer, self.label = viewer, label

    def publish(self, robot: str, records: list[FrameRecord]) -> None:
        if records:
            self.viewer.publish(robot, records[-1], self.label)


class Into:
    """Another stream as an output: its outputs and its recording get the frames (a teleoperation link solves
    on sessions of its own and records into the HTTP session it is bound to)."""

    def __init__(self, stream: Stream):
        self.stream = stream

    def publish(self, robot: str, records: list[FrameRecord]) -> None:
        self.stream.publish(robot, records)


class Written:
    """A recording's open episode as an output: every frame, on disk when ``publish`` returns — or, with
    ``every`` > 1, in appends of that many frames (a dataset run that would redo a lost video anyway) until
    ``flush``."""

    def __init__(self, writer: RecordingWriter, every: int = 1):
        self.writer, self.every = writer, every
        self._pending: list[FrameRecord] = []

    def publish(self, robot: str, records: list[FrameRecord]) -> None:
        self._pending.extend(records)
        if len(self._pending) >= self.every:
            self.flush()

    def flush(self) -> None:
        batch, self._pending = self._pending, []
        if batch:
            self.writer.append(batch)
