"""What the browser viewer costs a stream: the per-frame time of keypoints solved on a stream (the server's
``retarget_keypoints``, as ``/v1/stream`` calls it) without a viewer and with one drawing every frame it can,
in alternating blocks in one run; p50 and p99, and how many frames the viewer drew.

    .venv/bin/python bench/viewer_cost.py [--frames 600] [--blocks 6]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from handretarget.server import pipeline
from handretarget.server.detectors import Detectors
from handretarget.server.registry import RobotRegistry
from handretarget.server.sessions import server_stream
from handretarget.viewer.live import LiveViewer
from handretarget.viewer.viewer import Viewer

ROBOT = "allegro_right"


def block(robots, detectors, hands, viewer) -> list[float]:
    stream = server_stream(robots, detectors, viewer=viewer, label="bench")
    ms = []
    for k, p in enumerate(hands):
        start = time.perf_counter()
        pipeline.retarget_keypoints(robots, stream, ROBOT, p, frame="wrist", t=k / 30, seq=k)
        ms.append((time.perf_counter() - start) * 1e3)
        time.sleep(max(0.0, 1 / 60 - ms[-1] / 1e3))  # a 60 fps camera's pace, as a live stream arrives
    return ms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=600)
    parser.add_argument("--blocks", type=int, default=6)
    args = parser.parse_args()
    torch.set_num_threads(1)
    with np.load("fixtures/synthetic_sequences.npz") as data:
        seq = data["open_close"]
    hands = [seq[k % len(seq)] for k in range(args.frames // args.blocks)]
    robots, detectors = RobotRegistry(), Detectors(None, reason="not used")
    robots.warm_up(ROBOT)
    live = LiveViewer(Viewer(port=0), lambda name: robots.get(name).config)
    times = {"no viewer": [], "viewer": []}
    try:
        for b in range(args.blocks):
            kind = "viewer" if b % 2 else "no viewer"
            times[kind] += block(robots, detectors, hands, live if kind == "viewer" else None)
        drawn = live.drawn
    finally:
        live.close()
    out = {kind: {"frames": len(t), "p50_ms": round(float(np.percentile(t, 50)), 3),
                  "p99_ms": round(float(np.percentile(t, 99)), 3)} for kind, t in times.items()}  # fmt: skip
    out["viewer"]["drawn"] = drawn
    print(json.dumps(out))


if __name__ == "__main__":
    main()
