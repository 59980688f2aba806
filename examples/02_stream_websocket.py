"""Stream keypoints to a running service over its WebSocket and read the joints back.

Start the service first (``make serve``, or ``handretarget serve``), then:

    .venv/bin/python examples/02_stream_websocket.py [--url ws://127.0.0.1:8000/v1/stream] [--frames 10]

Each message is one hand of ``fixtures/synthetic_sequences.npz`` (already in the wrist frame), sent as
``{"type": "keypoints", "keypoints": [[x, y, z]] * 21, "frame": "wrist", "seq": i, "t": i / fps}``. The
client waits for each reply before sending the next: the server keeps only the newest unsolved message,
so a client that sends faster than it solves sees some seqs skipped (counted in the reply's ``dropped``).
One line per reply: its seq, whether it converged, the server's time on it and the joints (rad).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from websockets.sync.client import connect

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "synthetic_sequences.npz"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", default="ws://127.0.0.1:8000/v1/stream")
    parser.add_argument("--motion", default="wave", choices=("open_close", "pinch", "wave"))
    parser.add_argument("--frames", type=int, default=10, help="how many frames of the motion to send")
    parser.add_argument("--token", help="bearer token, if the service was started with HANDRETARGET_TOKEN")
    args = parser.parse_args()

    with np.load(FIXTURE) as data:
        kp, fps = data[args.motion][: args.frames], float(data["fps"])  # (T, 21, 3) wrist frame
    headers = {"Authorization": f"Bearer {args.token}"} if args.token else None
    with connect(args.url, additional_headers=headers, open_timeout=10) as ws:
        for i, hand in enumerate(kp, start=1):
            message = {"type": "keypoints", "keypoints": hand.tolist(), "frame": "wrist", "seq": i, "t": i / fps}
            ws.send(json.dumps(message))
            reply = json.loads(ws.recv(timeout=10))
            if reply["type"] == "error":
                raise SystemExit(f"seq {reply.get('seq')}: {reply['error']['code']}: {reply['error']['message']}")
            qpos = " ".join(f"{q:+.3f}" for q in reply["qpos"])
            print(
                f"seq {reply['seq']} converged {reply['converged']} server_ms {reply['server_ms']:.2f} "
                f"dropped {reply['dropped']} qpos {qpos}"
            )


if __name__ == "__main__":
    main()
