"""One video → its output, in whichever process runs it (a pool worker, a Ray worker): ``process_video``.

The worker writes straight to the task's output (a folder every worker sees) and returns only a small summary
of JSON-able values. The output is written under a ``.partial-`` name beside it and moved into place whole
(``os.replace``), so a worker that dies leaves no output, only a partial file a later run removes.

Each process builds its mapper once per config (cached; ``track`` resets it per video) and a fresh
MediaPipe detector per video (its tracking state belongs to one stream).
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
import traceback
import uuid
from contextlib import closing
from pathlib import Path

import numpy as np

from handretarget.dataset.tasks import PARTIAL, VideoTask
from handretarget.dataset.trajectory import process_frames, stack_rows, track
from handretarget.errors import InvalidInput, RetargetError
from handretarget.record import RecordingMeta, RecordingStore
from handretarget.retarget.mappers import Mapper, load_mapper
from handretarget.stream import Stream, Written
from handretarget.vision.detector import HandDetector
from handretarget.vision.factory import make_detector
from handretarget.vision.mediapipe_hands import model_complexity
from handretarget.vision.video_file import open_video, read_frames

log = logging.getLogger(__name__)

SUMMARY_NAME = "video.json"  # lerobot format: beside the recording, what the video gave
APPEND_EVERY = 30  # frames per recording transaction: a partial recording is thrown away, so no need for one each

_mappers: dict[str, Mapper] = {}
_prepared = False


def prepare_process() -> None:
    """Once per worker process: one torch thread and one OpenCV thread, so N workers on N cores do not fight
    over them (the videos are the parallelism)."""
    global _prepared
    if not _prepared:
        import cv2
        import torch

        torch.set_num_threads(1)
        cv2.setNumThreads(1)
        _prepared = True


def mapper_for(config: str) -> Mapper:
    if config not in _mappers:
        _mappers[config] = load_mapper(config)
    return _mappers[config]


def process_video(task: VideoTask) -> dict:
    """Detect and retarget one video into ``task.output``; a summary (``result``). Never raises for a bad
    video or a failed write: the summary says ``failed`` and why, and nothing is left under the output name."""
    prepare_process()
    start = time.perf_counter()
    try:
        cap, fps, _ = open_video(task.video)  # before the mapper, so a bad file fails fast
        try:
            r = mapper_for(task.config)
            start = time.perf_counter()  # the video's own time: the first video of a process builds the mapper
            with closing(read_frames(cap, task.max_frames)) as frames:  # its reader thread ends before release
                write = _write_npz if task.fmt == "npz" else _write_recording
                counts = write(task, frames, r, fps)
        finally:
            cap.release()
    except Exception as exc:  # one video's failure is reported, never the end of the run
        if not isinstance(exc, RetargetError | OSError):
            log.error("%s: %s", task.video, traceback.format_exc())
        return result(task, "failed", error=f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - start)
    return result(task, "done", seconds=time.perf_counter() - start, **counts)


def result(task: VideoTask, status: str, *, frames: int = 0, detected: int = 0, retargeted: int = 0,
           seconds: float = 0.0, error: str | None = None) -> dict:  # fmt: skip
    """What travels back from a worker: names, counts and a status, nothing bigger."""
    return {"name": task.name, "video": task.video, "output": task.output, "status": status, "frames": frames,
            "detected": detected, "retargeted": retargeted, "seconds": round(seconds, 3), "error": error,
            "pid": os.getpid()}  # fmt: skip


def _partial(final: Path) -> Path:
    return final.with_name(f".{final.name}{PARTIAL}{uuid.uuid4().hex[:8]}")


def _detector(task: VideoTask) -> HandDetector:
    """A fresh tracking detector for the task's video."""
    return make_detector("mediapipe", static_image_mode=False, mirrored=task.mirrored,
                         model_complexity=model_complexity(task.detector_model))  # fmt: skip


def _write_npz(task: VideoTask, frames, r: Mapper, fps: float) -> dict:
    with closing(Stream.of(r, detector=lambda: _detector(task))) as stream:
        rows = process_frames(frames, stream, r.config.name, fps)
    if not rows["detected"]:
        raise InvalidInput(f"{task.video}: no frames could be read")
    arrays = stack_rows(rows, fps, r)
    final = Path(task.output)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = _partial(final)
    try:
        with tmp.open("wb") as f:  # a file object, so numpy does not append a second .npz
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, final)
    finally:
        tmp.unlink(missing_ok=True)
    return {"frames": len(arrays["detected"]), "detected": int(arrays["detected"].sum()),
            "retargeted": int(arrays["retargeted"].sum())}  # fmt: skip


def _write_recording(task: VideoTask, frames, r: Mapper, fps: float) -> dict:
    """OUT/recordings/<name>/: a recording store holding one recording of one episode, and SUMMARY_NAME."""
    final = Path(task.output)
    final.parent.mkdir(parents=True, exist_ok=True)
    staging = _partial(final)
    counts = {"frames": 0, "detected": 0, "retargeted": 0}
    try:
        meta = RecordingMeta.of(r.config, source=f"video {task.video}")
        writer = RecordingStore(staging, synchronous="NORMAL").create(meta)
        try:
            writer.begin_episode(Path(task.video).name)
            written = Written(writer, every=APPEND_EVERY)
            with closing(Stream.of(r, detector=lambda: _detector(task), outputs=[written])) as stream:
                for f in track(frames, stream, r.config.name, fps):
                    counts["frames"] += 1
                    counts["detected"] += f.seen.detection is not None
                    counts["retargeted"] += f.seen.result is not None
            written.flush()
        finally:
            writer.close()
        if counts["frames"] == 0:
            raise InvalidInput(f"{task.video}: no frames could be read")
        body = {"video": task.video, "recording": writer.id, **counts}
        (staging / SUMMARY_NAME).write_text(json.dumps(body) + "\n")
        os.replace(staging, final)  # a folder: fails if another run finished it meanwhile, which is reported
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return counts
