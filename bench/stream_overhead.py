"""What the one stream path costs per frame: the shared recording streamed on a mapper's bare session and on
a ``Stream`` of that mapper (no outputs: its lock, bookkeeping and publish), alternating, in one process.

    python bench/stream_overhead.py [--config allegro_right] [--rounds 7]

Prints each round's median per-frame ms for both, and the median over rounds of their difference (µs).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from handretarget.cli.io import RECORDING
from handretarget.retarget.mappers import load_mapper
from handretarget.stream import Stream


def _median_ms(solve, kps: np.ndarray) -> float:
    ms = []
    for t, k in enumerate(kps):
        start = time.perf_counter()
        solve(k, t / 30)
        ms.append((time.perf_counter() - start) * 1e3)
    return float(np.median(ms))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default="allegro_right")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    torch.set_num_threads(1)
    kps = np.load(RECORDING)["keypoints"]
    mapper = load_mapper(args.config)
    name = mapper.config.name
    mapper.new_session().retarget(kps[0], frame="wrist")  # the kernels loaded before anything is timed
    bare, streamed = [], []
    for _ in range(args.rounds):
        session = mapper.new_session()
        bare.append(_median_ms(lambda k, t, s=session: s.retarget(k, frame="wrist", timestamp=t), kps))
        stream = Stream.of(mapper)
        streamed.append(_median_ms(lambda k, t, s=stream: s.solve(name, k, frame="wrist", t=t), kps))
        print(f"session {bare[-1]:.4f} ms   stream {streamed[-1]:.4f} ms")
    diff_us = 1e3 * float(np.median(np.array(streamed) - np.array(bare)))
    print(f"{args.config}, {len(kps)} frames × {args.rounds} rounds: median stream − session {diff_us:.1f} µs a frame "
          f"(session median {np.median(bare):.4f} ms)")


if __name__ == "__main__":
    main()
