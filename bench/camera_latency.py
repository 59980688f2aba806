"""A 60 fps camera through ``/v1/stream``, detector options side by side: each option's server answers the
shared 1280×720 video's JPEGs (quality 90) (1) one at a time (``ws_load.py --latency``: round trip, and
this process's own decode and MediaPipe time on the same frames) and (2) at 60 fps from one client
(``ws_load.py --jpeg --clients 1 --fps 60``: every frame answered or dropped by latest-wins, round trip =
camera frame sent → command back). Options alternate within each round; medians over the rounds.

    .venv/bin/python bench/camera_latency.py [--rounds 3] [--seconds 10] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OPTIONS = {  # name → (detector model, decode min side)
    "full model, decode ≥ 360 px (default)": ("full", 360),
    "lite model, decode ≥ 360 px": ("lite", 360),
    "lite model, decode ≥ 180 px": ("lite", 180),
}


def ws_load(*args: str) -> dict:
    out = subprocess.run([sys.executable, str(REPO / "bench" / "ws_load.py"), *args], capture_output=True,
                         text=True, check=True, cwd=REPO, env=os.environ | {"PYTHONWARNINGS": "ignore"})  # fmt: skip
    return json.loads(out.stdout[out.stdout.index("{"):])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=10.0, help="length of each 60 fps run")
    p.add_argument("--json", type=Path)
    args = p.parse_args()
    runs: dict[str, list[dict]] = {name: [] for name in OPTIONS}
    for r in range(args.rounds):
        for name, (model, side) in OPTIONS.items():
            print(f"camera_latency: round {r + 1}/{args.rounds}, {name}", file=sys.stderr, flush=True)
            opts = ("--detector-model", model, "--decode-min-side", str(side))
            seq = ws_load("--latency", *opts)
            live = ws_load("--jpeg", "--clients", "1", "--fps", "60", "--seconds", str(args.seconds), *opts)
            runs[name].append({"sequential": seq, "60fps": live})
    if args.json:
        args.json.write_text(json.dumps(runs, indent=1))
    print(f"\nmedians of {args.rounds} rounds (each cell: the median of the rounds' values)\n")
    print("| option | one at a time: round trip p50 / p99 ms | MediaPipe p50 ms | decode p50 ms | 60 fps: "
          "answered / sent | dropped | round trip p50 / p99 ms |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name, rs in runs.items():
        def med(mode: str, key: str, rs=rs) -> float:
            return float(np.median([x[mode][key] for x in rs]))

        print(f"| {name} | {med('sequential', 'ws_rtt_ms_p50'):.1f} / {med('sequential', 'ws_rtt_ms_p99'):.1f} | "
              f"{med('sequential', 'mediapipe_detect_ms_p50'):.1f} | {med('sequential', 'jpeg_decode_ms_p50'):.1f} | "
              f"{med('60fps', 'answered'):.0f} / {med('60fps', 'sent'):.0f} | {med('60fps', 'dropped'):.0f} | "
              f"{med('60fps', 'rtt_ms_p50'):.1f} / {med('60fps', 'rtt_ms_p99'):.1f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
