"""A recorded trajectory in the viewer: play, pause, and a slider to scrub frame by frame.

The trajectory is what ``handretarget video`` or ``retarget`` writes (``qpos`` (T, N), ``joint_names``;
``keypoints_world`` (T, 21, 3) and ``fps`` where the file has them); the video's frames, when given, show
in the panel beside.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import cv2
import numpy as np

from handretarget.config import MapperConfig
from handretarget.errors import InvalidInput
from handretarget.viewer.human_scene import wrist_keypoints
from handretarget.viewer.viewer import Viewer, ViewFrame, panel_image

DEFAULT_FPS = 30.0


def read_trajectory(path: str | Path, joint_names) -> dict:
    """An npz → {qpos (T, N), keypoints (T, 21, 3) or None, fps}; InvalidInput naming what is missing or does
    not match the config's joints."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InvalidInput(f"{path}: not an npz file ({exc})") from None
    with data:
        if "qpos" not in data.files:
            raise InvalidInput(f"{path}: no 'qpos' array (has {sorted(data.files)}); write one with handretarget "
                               "video or retarget")  # fmt: skip
        qpos = np.asarray(data["qpos"], dtype=np.float64)
        if qpos.ndim != 2 or len(qpos) == 0:
            raise InvalidInput(f"{path}: qpos must be (T, N) with T ≥ 1, got {qpos.shape}")
        names = [str(n) for n in data["joint_names"]] if "joint_names" in data.files else None
        if names is not None and names != list(joint_names):
            raise InvalidInput(f"{path}: its joints {names} are not the config's {list(joint_names)}; pass the "
                               "config it was made with (--config)")  # fmt: skip
        if qpos.shape[1] != len(joint_names):
            raise InvalidInput(f"{path}: qpos has {qpos.shape[1]} joints, the config {len(joint_names)}")
        keypoints = np.asarray(data["keypoints_world"], float) if "keypoints_world" in data.files else None
        if keypoints is not None and keypoints.shape != (len(qpos), 21, 3):
            raise InvalidInput(f"{path}: keypoints_world must be ({len(qpos)}, 21, 3), got {keypoints.shape}")
        fps = float(data["fps"]) if "fps" in data.files and float(data["fps"]) > 0 else DEFAULT_FPS
    return {"qpos": qpos, "keypoints": keypoints, "fps": fps}


def read_video_frames(path: str | Path, count: int) -> list[np.ndarray]:
    """The first ``count`` frames of a video, each as the panel shows it (``panel_image``) (held in memory: scrubbing
    must not seek in the file)."""
    cap = cv2.VideoCapture(str(path))
    if not Path(path).is_file() or not cap.isOpened():
        raise InvalidInput(f"{path}: not a readable video")
    frames: list[np.ndarray] = []
    try:
        while len(frames) < count:
            ok, bgr = cap.read()
            if not ok:
                break
            frames.append(panel_image(bgr))
    finally:
        cap.release()
    return frames


class Playback:
    """``qpos`` (T, N) rad in ``viewer``; ``keypoints`` (T, 21, 3) world metres or None; ``frames``: one RGB
    image per frame (or fewer), or None. ``seek(t)`` shows frame t; ``play``/``pause`` run it at ``fps``."""

    def __init__(self, viewer: Viewer, config: MapperConfig, qpos: np.ndarray, *, keypoints=None,
                 fps: float = DEFAULT_FPS, frames: list[np.ndarray] | None = None, name: str = "") -> None:  # fmt: skip
        self.viewer, self.config, self.qpos = viewer, config, np.asarray(qpos, dtype=np.float64)
        self.keypoints, self.fps, self.frames, self.name = keypoints, fps, frames or [], name
        self.t = 0
        self._lock = threading.RLock()  # setting the slider may call seek back
        self._playing = threading.Event()
        self._closed = threading.Event()
        gui = viewer.server.gui
        with gui.add_folder("playback", order=-1):
            self._slider = gui.add_slider("frame", min=0, max=max(1, len(self.qpos) - 1), step=1, initial_value=0,
                                          disabled=len(self.qpos) < 2)  # fmt: skip
            self._button = gui.add_button("Play")
            self._loop = gui.add_checkbox("loop", initial_value=True)
        self._slider.on_update(lambda _: self.seek(int(self._slider.value)))
        self._button.on_click(lambda _: self.pause() if self.playing else self.play())
        self._thread = threading.Thread(target=self._run, name="playback", daemon=True)
        self._thread.start()
        self.seek(0)

    @property
    def playing(self) -> bool:
        return self._playing.is_set()

    def frame(self, t: int) -> ViewFrame:
        q = self.qpos[t]
        p_wrist = None
        if self.keypoints is not None and np.isfinite(self.keypoints[t]).all():
            p_wrist = wrist_keypoints(self.keypoints[t], "world", self.config.hand)
        image = self.frames[t] if t < len(self.frames) else None
        shown = q if np.isfinite(q).all() else None  # NaN rows: before the first hand, nothing to show yet
        caption = f"**{self.name}** · frame {t + 1}/{len(self.qpos)} · {t / self.fps:.2f} s"
        return ViewFrame(qpos=shown, p_wrist=p_wrist, image=image, caption=caption)

    def seek(self, t: int) -> None:
        """Show frame t (clipped to the trajectory)."""
        with self._lock:
            self.t = int(np.clip(t, 0, len(self.qpos) - 1))
            self.viewer.show(self.config, self.frame(self.t))
            if int(self._slider.value) != self.t:
                # viser defines the setter apart from its getter, which mypy reads as a read-only property
                self._slider.value = self.t  # type: ignore[misc]

    def play(self) -> None:
        self._button.label = "Pause"
        self._playing.set()

    def pause(self) -> None:
        self._button.label = "Play"
        self._playing.clear()

    def _run(self) -> None:
        while not self._closed.is_set():
            if not self._playing.wait(timeout=0.2):
                continue
            start = time.monotonic()
            nxt = self.t + 1
            if nxt >= len(self.qpos):
                if not self._loop.value:
                    self.pause()
                    continue
                nxt = 0
            self.seek(nxt)
            time.sleep(max(0.0, 1.0 / self.fps - (time.monotonic() - start)))

    def close(self) -> None:
        self._closed.set()
        self._playing.clear()
        self._thread.join(timeout=5)
