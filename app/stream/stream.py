"""``Stream``: one stream's state from input to robot, whatever the device — the mappers' sessions (warm start
and output filter, per robot), the tracking hand detector its images need, and where its frames go.

Every way in runs on it: the service's WebSockets and sessions, ``handretarget live``, ``record``, ``video``,
``exo``'s relay and the dataset worker. An input device (``handretarget.human.devices``, opened by the stream
on first use) turns a reading into a hand (keypoints, or a one-frame ``HandState``) and the part a recording
keeps; the stream does the rest: solve on the robot's session, then publish (the outputs: viewer,
recording; the command outputs, per robot: UDP). It keeps one session per robot, so one
stream can drive two robots (two hands) without a second copy.

Frames are solved one at a time, in order: every call holds ``lock`` (re-entrant, so a caller may hold it
around several calls).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Protocol

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.devices import Device, DeviceOptions, Reading, open_device
from handretarget.human.devices.base import Side
from handretarget.human.state import HandState
from handretarget.record import FrameRecord, HumanInput
from handretarget.record.build import hand_frame, image_frame, keypoint_frames
from handretarget.retarget.base import Mapper, RetargetResult, Session
from handretarget.retarget.filters import FilterParams
from handretarget.stream.outputs import CommandOutput, Output
from handretarget.stream.seen import Seen, look
from handretarget.vision.detector import HandDetector


class Recording(Output, Protocol):
    """A recording attached to a running stream (an HTTP session's): stopped when the stream ends."""

    def stop(self, reason: str) -> None: ...


class Stream:
    def __init__(
        self,
        mappers: Callable[[str], Mapper] | None,
        *,
        detector: Callable[[], HandDetector] | None = None,
        filter: FilterParams | None = None,
        warm_start: bool = True,
        outputs: Sequence[Output] = (),
        commands: Mapping[str, Sequence[CommandOutput]] | None = None,
        devices: DeviceOptions | None = None,
        label: str = "stream",
        clock: Callable[[], float] | None = None,
    ):
        """``mappers``: robot name → its mapper (None: a stream that only detects); ``detector``: makes the
        tracking detector, on the first image; ``filter``: every session's output filter instead of its
        config's; ``warm_start`` False: each frame solved from the rest pose; ``commands``: per robot, where
        its commands go (a robot's commands reach its own outputs only); ``devices``: what its input devices
        are read with; ``label``: the stream's name where it is shown; ``clock``: a live stream's clock (s),
        which times the command limiter's step for a frame that comes without the client's ``t``; without
        one (a file) such frames are one frame apart at the filter's rate."""
        self.lock = threading.RLock()
        self._mappers, self._make_detector = mappers, detector
        self.filter, self.warm_start, self.label, self.clock = filter, warm_start, label, clock
        self.outputs = list(outputs)
        self.commands = {robot: list(c) for robot, c in (commands or {}).items()}
        self.recorder: Recording | None = None  # attached and detached while the stream runs
        self._sessions: dict[str, Session] = {}
        self._device_options = devices
        self._devices: dict[tuple[str, str], Device] = {}
        self._detector: HandDetector | None = None
        self._start, self._count, self._closed = time.monotonic(), 0, False

    @classmethod
    def of(cls, mapper: Mapper, *, commands: Sequence[CommandOutput] = (), **options) -> Stream:
        """A stream of one robot, named by its config (``mapper.config.name``), its ``commands`` going to
        ``commands``; ``options`` as ``Stream``'s."""
        name = mapper.config.name

        def only(robot: str) -> Mapper:
            if robot != name:
                raise InvalidInput(f"robot: {robot!r}; this stream drives {name!r} only")
            return mapper

        return cls(only, commands={name: commands}, **options)

    def mapper(self, robot: str) -> Mapper:
        if self._mappers is None:
            raise InvalidInput(f"robot: {robot!r}; {self.label} drives no robot")
        return self._mappers(robot)

    def session(self, robot: str) -> Session:
        with self.lock:
            self._check_open()
            if robot not in self._sessions:
                self._sessions[robot] = self.mapper(robot).new_session(self.filter, warm_start=self.warm_start)
            return self._sessions[robot]

    def reset(self) -> None:
        """Forget every session's warm start and filter (a new take, a hand that left the view)."""
        with self.lock:
            for s in self._sessions.values():
                s.reset()

    def solve(self, robot: str, hand, *, human: HumanInput | None = None, frame: str = "world",
              landmarks: str = "world", image_size=None, t: float | None = None, seq: int | None = None,
              clock: float | None = None) -> RetargetResult:  # fmt: skip
        """One hand — keypoints (21, 3) in ``frame`` (``landmarks``, ``image_size`` as the mapper reads them),
        or a one-frame HandState (then ``human`` is required) — → the command, published before this returns.
        ``human``: what the device gave, as the recording keeps it (default: the keypoints as given); ``t`` and
        ``seq``: the client's, as sent; ``clock``: the filter's time where the caller keeps its own (default t)."""
        return self.solve_many(robot, [hand], human=None if human is None else [human], frame=frame,
                               landmarks=landmarks, image_size=image_size, t=t, seq=seq, clock=clock)[0]  # fmt: skip

    def read(self, robot: str, kind: str, data, *, t: float | None = None, seq: int | None = None,
             clock: float | None = None) -> RetargetResult:  # fmt: skip
        """One reading of the input device ``kind`` (its fields: a mapping or the device's ``Fields``) → the
        command for ``robot``, published with the reading as given; InvalidInput for a bad reading."""
        with self.lock:  # a device may keep state between readings: one reading at a time
            reading = self.device(kind, self.mapper(robot).config.hand).read(data)
            return self.solve_reading(robot, reading, t=t, seq=seq, clock=clock)

    def device(self, kind: str, side: Side) -> Device:
        """The stream's device of ``kind`` for a ``side`` hand, opened on first use (a device may keep state
        between readings, as a detector does)."""
        with self.lock:
            self._check_open()
            if (kind, side) not in self._devices:
                self._devices[kind, side] = open_device(kind, side, self._device_options)
            return self._devices[kind, side]

    def solve_reading(self, robot: str, reading: Reading, *, t: float | None = None, seq: int | None = None,
                      clock: float | None = None) -> RetargetResult:  # fmt: skip
        """One reading of an input device (``handretarget.human.devices``) → the command, published with the
        reading as the device gave it."""
        human = HumanInput(kind=reading.given, values=reading.values, frame=reading.given_frame)
        return self.solve(robot, reading.hand, human=human, frame=reading.frame, t=t, seq=seq, clock=clock)

    def solve_many(self, robot: str, hands: Sequence, *, human: Sequence[HumanInput] | None = None,
                   frame: str = "world", landmarks: str = "world", image_size=None, t: float | None = None,
                   seq: int | None = None, clock: float | None = None) -> list[RetargetResult]:  # fmt: skip
        """T hands in time order on the robot's session (``t`` applies to a single hand only), all published."""
        if human is None and any(isinstance(h, HandState) for h in hands):
            raise TypeError("Stream.solve_many: a HandState needs its human input, as the recording keeps it")
        t_each = t if len(hands) == 1 else None
        clock_each = (t if clock is None else clock) if len(hands) == 1 else None
        read = {"frame": frame, "landmarks": landmarks, "image_size": image_size}
        # T hands of one request have one arrival: they are a frame's time apart
        arrival = self.clock() if self.clock is not None and len(hands) == 1 else None
        with self.lock:
            session, results, ms = self.session(robot), [], []
            for hand in hands:
                start = time.perf_counter()
                results.append(session.retarget(hand, timestamp=clock_each, arrival=arrival, **read))
                ms.append((time.perf_counter() - start) * 1e3)

            def records() -> list[FrameRecord]:
                if human is None:
                    return keypoint_frames(np.asarray(hands, dtype=np.float64), results, ms, t=t_each, seq=seq, **read)
                return [hand_frame(h, r, m, t=t_each, seq=seq) for h, r, m in zip(human, results, ms, strict=True)]

            self._publish(robot, records, results, t_each, seq)
        return results

    def see(self, robot: str, rgb: np.ndarray, *, image: Callable[[], bytes], size: tuple[int, int] | None = None,
            t: float | None = None, seq: int | None = None) -> Seen:  # fmt: skip
        """One camera image (H, W, 3) uint8 RGB → the hand in it and the robot's command, or why there is none
        (never an error); published with ``image()`` (the encoded image, asked for only if an output records
        it). ``size``: the image's own (width, height) where ``rgb`` was decoded smaller."""
        size = size or (rgb.shape[1], rgb.shape[0])
        follows = self.mapper(robot).config.hand
        with self.lock:
            session = self.session(robot)
            arrival = None if self.clock is None else self.clock()
            seen = look(self.detector(), rgb, size, robot, follows,
                        lambda p: session.retarget(p, frame="world", timestamp=t, arrival=arrival))  # fmt: skip
            detection, result, reason, solve_ms = seen.detection, seen.result, seen.reason, seen.solve_ms

            def records() -> list[FrameRecord]:
                return [image_frame(image(), size, detection, result, solve_ms, reason, t=t, seq=seq)]

            self._publish(robot, records, [] if result is None else [result], t, seq)
        return seen

    def detector(self) -> HandDetector:
        with self.lock:
            self._check_open()
            if self._detector is None:
                if self._make_detector is None:
                    raise InvalidInput(f"{self.label}: this stream takes no images (it has no hand detector)")
                self._detector = self._make_detector()
            return self._detector

    def _publish(self, robot: str, records: Callable[[], list[FrameRecord]], results: list[RetargetResult],
                 t: float | None, seq: int | None) -> None:  # fmt: skip
        """Commands to the command outputs; records (built only if taken) to the outputs, the recording last:
        on disk when this returns, or its error raised."""
        for r in results:
            at = t if t is not None else time.monotonic() - self._start
            for c in self.commands.get(robot, ()):
                c.update(self._count if seq is None else seq, at, r.qpos)
            self._count += 1
        self.publish(robot, records)

    def publish(self, robot: str, records: Callable[[], list[FrameRecord]] | list[FrameRecord]) -> None:
        """Frame records to the outputs, the recording last (on disk when this returns, or its error raised);
        ``records`` may be what builds them, called only if an output takes them."""
        takers = [*self.outputs, *([] if self.recorder is None else [self.recorder])]
        if takers:
            built = records() if callable(records) else records
            for output in takers:
                output.publish(robot, built)

    def close(self, reason: str = "its stream ended") -> None:
        """Stop the attached recording and release the detector and the devices, each whatever the others do;
        a frame after this is refused (InvalidInput), and a second close does nothing."""
        with self.lock:
            if self._closed:
                return
            self._closed = True
            recorder = self.recorder
            parts = [*([] if recorder is None else [lambda: recorder.stop(reason)]),
                     *([] if self._detector is None else [self._detector.close]),
                     *(d.close for d in self._devices.values())]  # fmt: skip
            self._detector, self._devices = None, {}
            errors = []
            for close in parts:
                try:
                    close()
                except Exception as exc:  # the rest are still released; the first error is raised after
                    errors.append(exc)
            if errors:
                raise errors[0]

    def _check_open(self) -> None:
        if self._closed:
            raise InvalidInput(f"{self.label}: the stream has ended (its session was deleted or expired)")
