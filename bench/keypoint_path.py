"""Where a keypoint message's server time goes, piece by piece, in one process: decoding the JSON message
(``Decoder.decode``: parse and schema), the solve on a stream with its reply (``pipeline.retarget_keypoints``,
the ``result`` message's JSON), the compiled solve inside it alone (``solve_compiled``, the stream's own
1000 calls replayed) and the hop to the solver's worker thread; p50 and p99 over 1000 messages.

    .venv/bin/python bench/keypoint_path.py
"""

from __future__ import annotations

import asyncio
import json
import time

import numpy as np
import torch

from handretarget.server import messages, pipeline, wire
from handretarget.server.detectors import Detectors
from handretarget.server.registry import RobotRegistry
from handretarget.server.sessions import server_stream
from handretarget.server.transport import Decoder, _in_worker
from handretarget.solver import backend

N = 1000
ROBOT = "allegro_right"


def percentiles(us: list[float]) -> dict:
    return {"p50_us": round(float(np.percentile(us, 50)), 1), "p99_us": round(float(np.percentile(us, 99)), 1)}


def timed(fn) -> dict:
    us = []
    for k in range(N):
        start = time.perf_counter()
        fn(k)
        us.append((time.perf_counter() - start) * 1e6)
    return percentiles(us)


async def _hops() -> dict:
    us = []
    for _ in range(N):
        start = time.perf_counter()
        await _in_worker(lambda: None)
        us.append((time.perf_counter() - start) * 1e6)
    return percentiles(us)


def main() -> None:
    torch.set_num_threads(1)
    with np.load("fixtures/synthetic_sequences.npz") as data:
        seq = data["open_close"]
    decoder = Decoder({"keypoints": messages.KeypointsMessage}, binary=None, max_bytes=8 << 20)
    texts = [json.dumps({"type": "keypoints", "keypoints": np.round(seq[k % len(seq)], 6).tolist(), "seq": k,
                         "t": k / 60, "frame": "wrist"}) for k in range(N)]  # fmt: skip
    robots = RobotRegistry()
    robots.warm_up(ROBOT)
    stream = server_stream(robots, Detectors(None, reason="not used"), label="bench")
    decoded = [decoder.decode({"text": t}) for t in texts]
    names = robots.get(ROBOT).joint_names

    def solve(k: int) -> str:
        m = decoded[k]
        res = pipeline.retarget_keypoints(robots, stream, ROBOT, m.keypoints, frame="wrist", t=m.t, seq=m.seq)
        return wire.command(messages.ResultMessage, ROBOT, names, res).to_json()

    calls = []  # the stream's solve_compiled arguments, recorded while solve_and_reply is timed

    def recorded(*args, **kw):
        calls.append((args, kw))
        return compiled(*args, **kw)

    compiled, backend.solve_compiled = backend.solve_compiled, recorded
    try:
        out = {"decode": timed(lambda k: decoder.decode({"text": texts[k]})), "solve_and_reply": timed(solve)}
    finally:
        backend.solve_compiled = compiled
    out["kernel"] = timed(lambda k: compiled(*calls[k][0], **calls[k][1]))
    out["worker_hop"] = asyncio.run(_hops())
    print(json.dumps(out))


if __name__ == "__main__":
    main()
