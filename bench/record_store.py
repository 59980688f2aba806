"""Recording benchmark (not part of ``make test``): what the store sustains, and what recording adds to a frame.

1. Store: frames committed one per transaction (as the server commits them), ``synchronous=FULL`` against
   ``NORMAL``, for keypoint frames and for 1280×720 JPEG frames (the shared video's at quality 97, about
   100 kB; random-noise JPEGs of that size where the video is absent). Prints frames/s, the median of
   ``--repeats``.
2. Server: starts ``handretarget serve`` on a free 127.0.0.1 port with a temporary data directory, opens two
   sessions, records one, and sends each frame to both WebSockets in turn, one at a time (no frame dropped):
   median ``server_ms`` and client round trip with and without recording, side by side in the same run.

    .venv/bin/python bench/record_store.py [--dir DIR] [--frames 1000] [--jpeg-frames 200] [--server-frames 300]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import ws_load  # the sibling benchmark: server start/stop, the shared frames

from handretarget.record import HumanInput, RecordingMeta, RecordingStore
from handretarget.record.build import hand_frame, image_frame

JOINTS = [f"joint_{i}.0" for i in range(16)]


class _Answer:
    def __init__(self, qpos):
        self.qpos, self.cost, self.iterations, self.converged = qpos, 0.01, 9, True


JPEG_QUALITY = 97  # about 100 kB for a 1280×720 frame of the shared video


def jpeg_frames(n: int) -> tuple[list[bytes], str]:
    import cv2

    if ws_load.VIDEO.is_file():
        cap, out = cv2.VideoCapture(str(ws_load.VIDEO)), []
        while len(out) < n and (got := cap.read())[0]:
            out.append(cv2.imencode(".jpg", got[1], [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])[1].tobytes())
        cap.release()
        return out, f"shared video, quality {JPEG_QUALITY}"
    rng = np.random.default_rng(0)
    noise = [rng.integers(0, 256, (720, 1280, 3), dtype=np.uint8) for _ in range(4)]
    out = [cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 20])[1].tobytes() for img in noise]
    return [out[i % 4] for i in range(n)], "random noise, quality 20"


def store_rate(directory: Path, synchronous: str, frames: list) -> float:
    store = RecordingStore(directory / synchronous.lower(), synchronous=synchronous)
    writer = store.create(RecordingMeta(robot="allegro_right", joint_names=JOINTS, config="{}"))
    writer.begin_episode("bench")
    start = time.perf_counter()
    for f in frames:
        writer.append([f])
    elapsed = time.perf_counter() - start
    writer.close()
    shutil.rmtree(store.root)
    return len(frames) / elapsed


def bench_store(directory: Path, args) -> dict:
    rng = np.random.default_rng(0)
    kp = [hand_frame(HumanInput(kind="keypoints", values=rng.normal(size=(21, 3)), frame="wrist"),
                     _Answer(rng.normal(size=16)), 2.0, t=i / 30, seq=i) for i in range(args.frames)]  # fmt: skip
    jpegs, source = jpeg_frames(args.jpeg_frames)
    images = [image_frame(j, (1280, 720), None, _Answer(rng.normal(size=16)), 2.0, None, t=i / 30, seq=i)
              for i, j in enumerate(jpegs)]  # fmt: skip
    out = {"jpeg_source": source, "jpeg_kb_median": round(float(np.median([len(j) for j in jpegs])) / 1e3, 1)}
    for name, frames in (("keypoints", kp), ("jpeg", images)):
        for sync in ("FULL", "NORMAL"):
            rates = [store_rate(directory, sync, frames) for _ in range(args.repeats)]
            out[f"{name}_{sync.lower()}_fps"] = round(float(np.median(rates)), 1)
    return out


def bench_server(directory: Path, args) -> dict:
    import httpx
    from websockets.sync.client import connect

    os.environ["HANDRETARGET_DATA_DIR"] = str(directory / "server-data")
    port = ws_load.free_port()
    proc = ws_load.start_server(port, directory / "server.log")
    base = f"127.0.0.1:{port}"
    try:
        on, off = (httpx.post(f"http://{base}/v1/sessions", json={}).json()["session"] for _ in range(2))
        r = httpx.post(f"http://{base}/v1/recordings", json={"session": on, "task": "bench"})
        r.raise_for_status()
        keypoints, _ = ws_load.keypoint_frames()
        jpegs, _ = jpeg_frames(args.server_frames // 2)
        kinds = {
            "keypoints": [json.dumps({"type": "keypoints", "keypoints": k.tolist(), "seq": i, "frame": "wrist"})
                          for i, k in enumerate(keypoints[: args.server_frames])],
            "jpeg": jpegs,
        }  # fmt: skip
        out = {}
        for kind, messages in kinds.items():
            times = {"on": ([], []), "off": ([], [])}
            with connect(f"ws://{base}/v1/stream?session={on}", compression=None, max_size=2**24) as a, connect(
                f"ws://{base}/v1/stream?session={off}", compression=None, max_size=2**24
            ) as b:
                for m in messages:
                    for label, ws in (("on", a), ("off", b)):
                        start = time.perf_counter()
                        ws.send(m)
                        reply = json.loads(ws.recv(timeout=30))
                        if reply["type"] != "result":
                            sys.exit(f"record_store: {reply}")
                        times[label][0].append(reply["server_ms"])
                        times[label][1].append((time.perf_counter() - start) * 1e3)
            on_ms, off_ms = np.array(times["on"][0]), np.array(times["off"][0])
            out[kind] = {
                "frames": len(messages),
                "server_ms_p50_recording": round(float(np.median(on_ms)), 3),
                "server_ms_p50_not_recording": round(float(np.median(off_ms)), 3),
                "added_ms_p50_paired": round(float(np.median(on_ms - off_ms)), 3),
                "rtt_ms_p50_recording": round(float(np.median(times["on"][1])), 3),
                "rtt_ms_p50_not_recording": round(float(np.median(times["off"][1])), 3),
            }
        got = httpx.get(f"http://{base}/v1/recordings/{r.json()['id']}").json()
        out["recorded_frames"] = got["frames"]
        return out
    finally:
        ws_load.stop_server(proc)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dir", help="where to write (default: a temporary directory); the disk is what is measured")
    parser.add_argument("--frames", type=int, default=1000, help="keypoint frames per store run")
    parser.add_argument("--jpeg-frames", type=int, default=200, help="JPEG frames per store run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--server-frames", type=int, default=300, help="keypoint messages per connection")
    parser.add_argument("--no-server", action="store_true", help="the store figures only")
    args = parser.parse_args()
    directory = Path(tempfile.mkdtemp(prefix="handretarget-record-bench-", dir=args.dir))
    try:
        report = {"dir": str(directory), "cpus": os.cpu_count(), "store": bench_store(directory, args)}
        if not args.no_server:
            report["server"] = bench_server(directory, args)
    finally:
        shutil.rmtree(directory, ignore_errors=True)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
