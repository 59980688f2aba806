"""Short clips cut from the shared video (640×360, 30 fps), for the dataset tests; written with cv2."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import cv2
import pytest

from handretarget.cli.main import main

VIDEO = Path(__file__).resolve().parents[2] / ".." / "shared" / "fixtures" / "human_hand_video.mp4"
FRAMES = 16
SIZE = (640, 360)


def make_clips(directory: Path, n: int, frames: int = FRAMES, stride: int = 40) -> list[Path]:
    """``n`` clips of ``frames`` frames each, clip i starting at frame i·stride; skips without the shared video."""
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    directory.mkdir(parents=True, exist_ok=True)
    cap = cv2.VideoCapture(str(VIDEO))
    source = [cap.read()[1] for _ in range((n - 1) * stride + frames)]
    cap.release()
    paths = []
    for i in range(n):
        path = directory / f"clip{i}.mp4"
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, SIZE)
        for bgr in source[i * stride : i * stride + frames]:
            writer.write(cv2.resize(bgr, SIZE, interpolation=cv2.INTER_AREA))
        writer.release()
        paths.append(path)
    return paths


def run_cli(*args) -> tuple[int, str, str]:
    """``handretarget ARGS`` in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()
