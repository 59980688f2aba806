"""WebSocket load and latency benchmark for ``handretarget serve`` (not part of ``make test``).

Starts its own server on 127.0.0.1 (a free port, a subprocess) unless ``--url`` names one, then:

- default: N clients, each sending keypoint messages at F fps for S seconds
  (``../shared/fixtures/human_hand_right_wrist_frame.npz``, else ``fixtures/synthetic_sequences.npz``);
- ``--jpeg``: the same, sending the shared video's frames as binary JPEG messages;
- ``--latency``: one client sends the video's JPEG frames one at a time (each after the previous answer);
  before each send the script decodes the same frame and runs its own MediaPipe detector on it, so the
  service's JPEG → qpos time and MediaPipe's own time come from the same run, frame by frame.

Every loop is bounded in count and time and stops by itself. Prints errors, dropped frames, p50/p99 of the
client round trip and of ``server_ms``, and the server process's peak RSS.

    .venv/bin/python bench/ws_load.py --clients 16 --fps 30 --seconds 60
    .venv/bin/python bench/ws_load.py --jpeg --clients 4 --fps 30 --seconds 20
    .venv/bin/python bench/ws_load.py --latency
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handretarget.server.settings import Settings  # noqa: E402  (after the path, so the script runs from any directory)
from handretarget.vision.mediapipe_hands import DEFAULT_MODEL, MODELS  # noqa: E402

SHARED = REPO / ".." / "shared" / "fixtures"
RECORDING = SHARED / "human_hand_right_wrist_frame.npz"
SYNTHETIC = REPO / "fixtures" / "synthetic_sequences.npz"
VIDEO = SHARED / "human_hand_video.mp4"
DRAIN_S = 5.0  # after the last send, how long a client waits for outstanding answers
DECODE_MIN_SIDE = Settings.model_fields["decode_min_side"].default


def keypoint_frames() -> tuple[np.ndarray, str]:
    if RECORDING.is_file():
        with np.load(RECORDING) as d:
            return d["keypoints"], f"{RECORDING.name} (621 real frames, wrist frame)"
    with np.load(SYNTHETIC) as d:
        kp = np.concatenate([d[k] for k in ("open_close", "pinch", "wave")])
    return kp, f"{SYNTHETIC.name} (synthetic, wrist frame)"


def video_jpegs(limit: int | None = None) -> list[bytes]:
    import cv2

    if not VIDEO.is_file():
        sys.exit(f"ws_load: --jpeg and --latency need the shared video: {VIDEO} is absent")
    cap = cv2.VideoCapture(str(VIDEO))
    out = []
    while limit is None or len(out) < limit:
        ok, bgr = cap.read()
        if not ok:
            break
        out.append(cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes())
    cap.release()
    return out


# ---- the server --------------------------------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int, log: Path, detector_model: str, decode_min_side: int) -> subprocess.Popen:
    import httpx

    cmd = [sys.executable, "-m", "handretarget.cli.main", "serve", "--port", str(port), "--log-level", "warning"]
    env = {**os.environ, "HANDRETARGET_DETECTOR_MODEL": detector_model,
           "HANDRETARGET_DECODE_MIN_SIDE": str(decode_min_side)}  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            sys.exit(f"ws_load: the server exited with {proc.returncode}; see {log}")
        try:
            if httpx.get(f"http://127.0.0.1:{port}/health", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    proc.terminate()
    sys.exit("ws_load: the server did not answer /health within 120 s")


def stop_server(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


class RssWatch:
    """Peak resident memory of a process: VmHWM from /proc where there is one, else psutil samples."""

    def __init__(self, pid: int | None):
        self.pid, self.samples = pid, [0]
        try:
            import psutil

            self._proc = psutil.Process(pid) if pid else None
        except ImportError:
            self._proc = None

    def sample(self) -> None:
        if self._proc is not None:
            with contextlib.suppress(Exception):  # the process may have just exited
                self.samples.append(self._proc.memory_info().rss)

    def peak_mib(self) -> float | None:
        if self.pid is None:
            return None
        try:
            for line in Path(f"/proc/{self.pid}/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
        except OSError:
            pass
        return max(self.samples) / 2**20 if max(self.samples) else None


# ---- clients -----------------------------------------------------------------------------------------------


@dataclass
class ClientStats:
    sent: int = 0
    results: int = 0
    no_hand: int = 0
    errors: list[str] = field(default_factory=list)
    dropped: int = 0  # the server's count at the last answer
    rtt_ms: list[float] = field(default_factory=list)
    server_ms: list[float] = field(default_factory=list)


async def run_client(url: str, messages: list, fps: float, seconds: float, offset: float, jpeg: bool) -> ClientStats:
    import websockets

    stats = ClientStats()
    sent_at: dict[int, float] = {}
    period = 1.0 / fps
    n_send = int(seconds * fps)
    async with websockets.connect(url, max_size=2**24, open_timeout=30, compression=None) as ws:

        async def receiver():
            while True:
                m = json.loads(await ws.recv())
                now = time.perf_counter()
                if m["type"] == "error":
                    stats.errors.append(f"{m['error']['code']}: {m['error']['message']}")
                    continue
                stats.results += 1
                stats.dropped = m["dropped"]
                stats.no_hand += m.get("hand", True) is None
                stats.server_ms.append(m["server_ms"])
                if m.get("seq") in sent_at:
                    stats.rtt_ms.append((now - sent_at.pop(m["seq"])) * 1e3)
                if m.get("seq") == n_send:
                    return

        recv = asyncio.create_task(receiver())
        start = time.perf_counter() + offset
        for i in range(n_send):
            await asyncio.sleep(max(0.0, start + i * period - time.perf_counter()))
            seq = i + 1
            msg = messages[i % len(messages)]
            sent_at[seq] = time.perf_counter()
            if jpeg:
                await ws.send(msg)  # binary: the server numbers images 1, 2, ... = seq
            else:
                await ws.send(json.dumps({"type": "keypoints", "keypoints": msg, "seq": seq, "t": i * period,
                                          "frame": "wrist"}))
            stats.sent += 1
            if recv.done():
                break
        try:
            await asyncio.wait_for(recv, timeout=DRAIN_S)
        except asyncio.TimeoutError:
            stats.errors.append(f"no answer to the last message within {DRAIN_S} s")
    return stats


def pct(values: list[float], q: float) -> float | None:
    return None if not values else round(float(np.percentile(values, q)), 3)


async def load(url: str, args, messages: list, rss: RssWatch) -> dict:
    async def watch():
        while True:
            rss.sample()
            await asyncio.sleep(0.5)

    watcher = asyncio.create_task(watch())
    tasks = [run_client(url, messages, args.fps, args.seconds, i / (args.fps * args.clients), args.jpeg)
             for i in range(args.clients)]
    t0 = time.perf_counter()
    results = await asyncio.gather(*tasks, return_exceptions=True)
    wall = time.perf_counter() - t0
    watcher.cancel()
    stats = [r for r in results if isinstance(r, ClientStats)]
    failures = [repr(r) for r in results if not isinstance(r, ClientStats)]
    rtt = [x for s in stats for x in s.rtt_ms]
    srv = [x for s in stats for x in s.server_ms]
    errors = [e for s in stats for e in s.errors] + failures
    sent = sum(s.sent for s in stats)
    return {
        "mode": "jpeg" if args.jpeg else "keypoints",
        "clients": args.clients,
        "fps_per_client": args.fps,
        "seconds": args.seconds,
        "wall_s": round(wall, 1),
        "sent": sent,
        "answered": sum(s.results for s in stats),
        "dropped": sum(s.dropped for s in stats),
        "no_hand": sum(s.no_hand for s in stats),
        "errors": len(errors),
        "first_errors": errors[:5],
        "answers_per_s": round(sum(s.results for s in stats) / wall, 1),
        "rtt_ms_p50": pct(rtt, 50),
        "rtt_ms_p99": pct(rtt, 99),
        "server_ms_p50": pct(srv, 50),
        "server_ms_p99": pct(srv, 99),
        "server_peak_rss_mib": None if rss.peak_mib() is None else round(rss.peak_mib(), 1),
    }


async def latency(url: str, jpegs: list[bytes], measure_local: bool, detector_model: str = DEFAULT_MODEL,
                  decode_min_side: int = DECODE_MIN_SIDE) -> dict:  # fmt: skip
    """One client, one frame at a time: each round trip is one frame's whole JPEG → qpos path. With
    ``measure_local``, each frame is also decoded (by the server's own decode function, at the server's reduced
    scale) and run through a MediaPipe detector of this process (the server's model) just before it is sent,
    so the timings alternate frame by frame under the same machine load."""
    import websockets

    local = None
    if measure_local:
        from handretarget.server.pipeline import read_image
        from handretarget.vision import make_detector
        from handretarget.vision.images import MAX_PIXELS
        from handretarget.vision.mediapipe_hands import model_complexity

        local = make_detector("mediapipe", static_image_mode=False, model_complexity=model_complexity(detector_model))
    rtt, srv, decode, detect, hands = [], [], [], [], 0
    try:
        async with websockets.connect(url, max_size=2**24, open_timeout=30, compression=None) as ws:
            for data in jpegs:
                if local is not None:
                    t0 = time.perf_counter()
                    rgb, _ = read_image(data, MAX_PIXELS, decode_min_side)  # the server's own decode
                    t1 = time.perf_counter()
                    local.detect(rgb)
                    decode.append((t1 - t0) * 1e3)
                    detect.append((time.perf_counter() - t1) * 1e3)
                t0 = time.perf_counter()
                await ws.send(data)
                m = json.loads(await asyncio.wait_for(ws.recv(), timeout=30))
                rtt.append((time.perf_counter() - t0) * 1e3)
                if m["type"] == "result":
                    srv.append(m["server_ms"])
                    hands += m["hand"] is not None
    finally:
        if local is not None:
            local.close()
    return {"rtt": rtt, "server": srv, "hands": hands, "decode": decode, "detect": detect}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--url", help="ws://HOST:PORT/v1/stream of a running server (default: start one here)")
    p.add_argument("--clients", type=int, default=16)
    p.add_argument("--fps", type=float, default=30.0, help="messages per second per client")
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--jpeg", action="store_true", help="send the shared video's frames as binary JPEG")
    p.add_argument("--latency", action="store_true", help="sequential JPEG round trips next to MediaPipe's time")
    p.add_argument("--frames", type=int, default=None, help="--latency/--jpeg: use the first N video frames")
    p.add_argument("--detector-model", choices=list(MODELS), default=DEFAULT_MODEL,
                   help="the server's MediaPipe model, and --latency's own")  # fmt: skip
    p.add_argument("--decode-min-side", type=int, default=DECODE_MIN_SIDE, metavar="N",
                   help="the server's JPEG decode size (shorter side, pixels), and --latency's own")  # fmt: skip
    args = p.parse_args()
    if not (1 <= args.clients <= 256 and 0 < args.fps <= 1000 and 0 < args.seconds <= 3600):
        p.error("--clients 1..256, --fps 0..1000, --seconds 0..3600")
    if args.decode_min_side < 1:
        p.error("--decode-min-side: at least 1")

    proc, rss = None, RssWatch(None)
    url = args.url
    if url is None:
        port = free_port()
        log = Path(os.environ.get("WS_LOAD_LOG", "/tmp/ws_load_server.log"))
        proc = start_server(port, log, args.detector_model, args.decode_min_side)
        rss = RssWatch(proc.pid)
        url = f"ws://127.0.0.1:{port}/v1/stream"
    try:
        if args.latency:
            jpegs = video_jpegs(args.frames)
            asyncio.run(latency(url, jpegs[:5], False))  # warm-up: the server builds its detector on the first image
            run = asyncio.run(latency(url, jpegs, True, args.detector_model, args.decode_min_side))
            mp_p50, rtt_p50 = float(np.median(run["detect"])), float(np.median(run["rtt"]))
            report = {
                "mode": "latency",
                "detector_model": args.detector_model,
                "decode_min_side": args.decode_min_side,
                "frames": len(jpegs),
                "frames_with_hand": run["hands"],
                "ws_rtt_ms_p50": pct(run["rtt"], 50),
                "ws_rtt_ms_p99": pct(run["rtt"], 99),
                "server_ms_p50": pct(run["server"], 50),
                "mediapipe_detect_ms_p50": pct(run["detect"], 50),
                "mediapipe_detect_ms_p99": pct(run["detect"], 99),
                "jpeg_decode_ms_p50": pct(run["decode"], 50),
                "overhead_over_mediapipe_ms_p50": round(rtt_p50 - mp_p50, 3),
                "overhead_over_decode_plus_mediapipe_ms_p50": round(
                    rtt_p50 - float(np.median(np.add(run["decode"], run["detect"]))), 3
                ),
                "paired_overhead_over_mediapipe_ms_p50": pct(np.subtract(run["rtt"], run["detect"]).tolist(), 50),
                "paired_overhead_over_decode_plus_mediapipe_ms_p50": pct(
                    np.subtract(run["rtt"], np.add(run["decode"], run["detect"])).tolist(), 50
                ),
                "server_peak_rss_mib": None if rss.peak_mib() is None else round(rss.peak_mib(), 1),
            }
        else:
            messages = video_jpegs(args.frames) if args.jpeg else [k.tolist() for k in keypoint_frames()[0]]
            if not args.jpeg:
                print(f"ws_load: keypoints from {keypoint_frames()[1]}", file=sys.stderr)
            else:  # the server builds its detector on a connection's first image: not part of the load
                asyncio.run(latency(url, messages[:5], False))
            report = asyncio.run(load(url, args, messages, rss))
    finally:
        if proc is not None:
            stop_server(proc)
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
