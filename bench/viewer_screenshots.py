"""Screenshots of the browser viewer as a user sees it: ``handretarget view`` playing the shared video's
trajectory, and ``handretarget serve --viewer-port`` fed the video's JPEGs over ``/v1/stream``.

    .venv/bin/handretarget video ../shared/fixtures/human_hand_video.mp4 -o /tmp/wave.npz
    PYTHONPATH=. .venv/bin/python bench/viewer_screenshots.py /tmp/wave.npz ../shared/fixtures/human_hand_video.mp4 \
        -o docs/img

Needs chromium and chromium-driver (apt). Writes viewer_playback.png and viewer_live.png into ``-o DIR``: the
docs' pictures with ``-o docs/img``; by default a new temporary directory, printed, so a trial run never
replaces them.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import websockets

from tests.browser import start_browser

HIDE_NOTICES = "document.querySelectorAll('[class*=Notification]').forEach(e => e.remove())"  # "software WebGL"


def shoot(driver, url: str, path: Path) -> None:
    driver.get(url)
    time.sleep(6)
    driver.execute_script(HIDE_NOTICES)
    time.sleep(1)
    driver.save_screenshot(str(path))
    print(f"wrote {path}", file=sys.stderr)


def playback(driver, npz: str, video: str, out: Path) -> None:
    cmd = [sys.executable, "-m", "handretarget.cli.main", "view", npz, "--video", video, "--port", "0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    try:
        shoot(driver, json.loads(proc.stdout.readline())["url"], out / "viewer_playback.png")
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)


async def _stream(video: str, port: int, frames: int) -> None:
    cap = cv2.VideoCapture(video)
    async with websockets.connect(f"ws://127.0.0.1:{port}/v1/stream") as ws:
        for i in range(frames):
            ok, bgr = cap.read()
            if not ok:
                break
            await ws.send(json.dumps({"type": "frame", "seq": i, "t": i / 30}))
            await ws.send(cv2.imencode(".jpg", bgr)[1].tobytes())
            await ws.recv()


def live(driver, video: str, out: Path, port: int = 8123, viewer_port: int = 8124) -> None:
    cmd = [sys.executable, "-m", "handretarget.cli.main", "serve", "--port", str(port),
           "--viewer-port", str(viewer_port)]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stderr:
            if "Application startup complete" in line:
                break
        driver.get(f"http://127.0.0.1:{viewer_port}/")
        asyncio.run(_stream(video, port, 200))
        shoot(driver, f"http://127.0.0.1:{viewer_port}/", out / "viewer_live.png")
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("npz", help="a trajectory from handretarget video")
    p.add_argument("video", help="the video it came from")
    p.add_argument("-o", "--output", type=Path, metavar="DIR",
                   help="where the two PNGs go, made if absent (docs/img for the docs; default: a new temporary "
                   "directory)")  # fmt: skip
    args = p.parse_args()
    out = args.output or Path(tempfile.mkdtemp(prefix="handretarget-screenshots-"))
    out.mkdir(parents=True, exist_ok=True)
    driver = start_browser()
    driver.set_window_size(1280, 760)
    try:
        playback(driver, args.npz, args.video, out)
        live(driver, args.video, out)
    finally:
        driver.quit()


if __name__ == "__main__":
    main()
