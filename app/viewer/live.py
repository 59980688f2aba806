"""The viewer of a live session: the server's streams and ``handretarget live`` publish each solved frame;
a thread of its own draws the newest at most ``max_fps`` times a second. Publishing never waits on the
browser, and a frame drawn late is replaced by a newer one, not queued (latest wins)."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Literal

from handretarget.config import MapperConfig
from handretarget.record import FrameRecord
from handretarget.viewer.human_scene import wrist_keypoints
from handretarget.viewer.viewer import Viewer, ViewFrame, decode_jpeg

log = logging.getLogger(__name__)


def caption(source: str, record: FrameRecord) -> str:
    """One line: the stream, the frame, and the solve (or why there is no command)."""
    seq = "" if record.client_seq is None else f" · frame {record.client_seq}"
    s = record.solver
    if record.qpos is None or s is None:
        how = record.reason or "no command"
    else:
        cost = "n/a" if s.cost is None else f"{s.cost:.2e}"
        how = f"{'converged' if s.converged else 'not converged'}, cost {cost}, {s.iterations} it, {s.ms:.2f} ms"
    return f"**{source}**{seq} · {how}"


def view_frame(record: FrameRecord, side: Literal["right", "left"], source: str) -> ViewFrame:
    """What the viewer shows of a recorded frame: its command, its keypoints in the wrist frame (other human
    inputs are not drawn), its camera image."""
    human = record.human
    p_wrist = None
    if human is not None and human.kind == "keypoints":
        p_wrist = wrist_keypoints(human.values, human.frame, side, record.image_size)
    image = decode_jpeg(record.image)
    return ViewFrame(qpos=record.qpos, p_wrist=p_wrist, image=image, caption=caption(source, record))


class LiveViewer:
    """``config_of(robot)``: the robot's config (its URDF, joints, wrist frame). Close it to stop the thread
    and the viser server."""

    def __init__(self, viewer: Viewer, config_of: Callable[[str], MapperConfig], max_fps: float = 30.0):
        self.viewer, self._config_of, self._period = viewer, config_of, 1.0 / max_fps
        self._latest: tuple[str, FrameRecord, str] | None = None
        self._ready = threading.Condition()
        self._closed = False
        self.drawn = 0  # frames drawn so far
        self._thread = threading.Thread(target=self._run, name="viewer", daemon=True)
        self._thread.start()

    def publish(self, robot: str, record: FrameRecord, source: str) -> None:
        """The newest frame of ``source`` (a stream's name) for ``robot``; returns at once."""
        with self._ready:
            self._latest = (robot, record, source)
            self._ready.notify()

    def _run(self) -> None:
        while True:
            with self._ready:
                self._ready.wait_for(lambda: self._latest is not None or self._closed)
                latest, self._latest = self._latest, None
                if self._closed or latest is None:  # wait_for returns once either holds: no frame means closed
                    return
            robot, record, source = latest
            start = time.monotonic()
            try:
                config = self._config_of(robot)
                self.viewer.show(config, view_frame(record, config.hand, source))
                self.drawn += 1
            except Exception:  # the viewer must never take a stream down; say what failed, go on
                log.exception("viewer: could not draw a frame of %s", source)
            time.sleep(max(0.0, self._period - (time.monotonic() - start)))

    def close(self) -> None:
        with self._ready:
            self._closed = True
            self._ready.notify()
        self._thread.join(timeout=5)
        self.viewer.close()
