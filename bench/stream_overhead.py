"""What the stream path costs per frame, in one process, alternating rounds over the shared recording:

- a ``Stream`` of the mapper (no outputs: its lock, bookkeeping and publish) against its bare session;
- the command limiter: a session with the config's limits against one with ``limits: {enabled: false}``,
  and the limiter alone on the solver's answers.

    python bench/stream_overhead.py [--config allegro_right] [--rounds 7]

Prints each round's medians and the medians over rounds of the differences (µs a frame).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from handretarget.cli.io import RECORDING
from handretarget.retarget.limiter import LimitParams
from handretarget.retarget.mappers import load_mapper
from handretarget.stream import Stream


def _median_us(step, items) -> float:
    us = []
    for t, item in enumerate(items):
        start = time.perf_counter()
        step(item, t / 30)
        us.append((time.perf_counter() - start) * 1e6)
    return float(np.median(us))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default="allegro_right")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    torch.set_num_threads(1)
    kps = np.load(RECORDING)["keypoints"]
    mapper = load_mapper(args.config)
    unlimited = type(mapper)(mapper.config.model_copy(update={"limits": LimitParams(enabled=False)}))
    name = mapper.config.name
    solved = mapper.retarget_batch(kps, frame="wrist", sequence=True).qpos  # the kernels load before any timing
    bare, streamed, free, alone = [], [], [], []
    for _ in range(args.rounds):
        for m, out in ((mapper, bare), (unlimited, free)):
            session = m.new_session()
            out.append(_median_us(lambda k, t, s=session: s.retarget(k, frame="wrist", timestamp=t), kps))
        stream = Stream.of(mapper)
        streamed.append(_median_us(lambda k, t, s=stream: s.solve(name, k, frame="wrist", t=t), kps))
        limiter = mapper.limiter()
        if limiter is not None:
            alone.append(_median_us(lambda q, t, lim=limiter: lim(q, t), solved))
        print(f"session {bare[-1]:.1f} µs   stream {streamed[-1]:.1f} µs   session without limits {free[-1]:.1f} µs"
              + (f"   limiter alone {alone[-1]:.1f} µs" if alone else ""))
    print(f"{args.config}, {len(kps)} frames × {args.rounds} rounds, medians a frame: stream − session "
          f"{np.median(np.array(streamed) - np.array(bare)):.1f} µs; session with − without limits "
          f"{np.median(np.array(bare) - np.array(free)):.1f} µs"
          + (f"; limiter alone {np.median(alone):.1f} µs" if alone else "") + f" (session {np.median(bare):.1f} µs)")


if __name__ == "__main__":
    main()
