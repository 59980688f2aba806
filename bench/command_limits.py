"""Every shipped config streamed over the shared recording at 30 fps, with its command limits and without
them (``limits: {enabled: false}``): steps above the joints' velocity limits, the largest step, and for the
vector configs the wrist→tip error, jitter and lag behind the human motion (``quality_metrics``). Configs
whose URDF is not here (``${urdf_dir}``) are left out.

    python bench/command_limits.py [--markdown]

Deterministic (no timing): the same code gives the same table on any machine.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from handretarget.cli.io import RECORDING
from handretarget.cli.markdown import table
from handretarget.config import available_configs
from handretarget.errors import UrdfMissing
from handretarget.quality import quality_metrics
from handretarget.retarget.limiter import LimitParams, steps_over
from handretarget.retarget.mappers import load_mapper
from handretarget.retarget.vector import Retargeter
from handretarget.stream import Stream


def _stream(mapper, kps: np.ndarray, t: np.ndarray) -> np.ndarray:
    stream, name = Stream.of(mapper), mapper.config.name
    return np.stack([stream.solve(name, p, frame="wrist", t=tk).qpos for p, tk in zip(kps, t, strict=True)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--markdown", action="store_true", help="the table docs/benchmarks.md shows")
    args = parser.parse_args()
    kps = np.load(RECORDING)["keypoints"]
    t = np.arange(len(kps)) / 30
    rows = []
    for name in available_configs():
        try:
            on = load_mapper(name)
        except UrdfMissing:  # a hand whose URDF the user brings, absent here
            continue
        off = type(on)(on.config.model_copy(update={"limits": LimitParams(enabled=False)}))
        v_max = on.velocity_limits[0]
        row = {"config": name, "velocity": float(np.median(v_max))}
        for label, mapper in (("off", off), ("on", on)):
            q = _stream(mapper, kps, t)
            row[f"{label}_over"] = int(steps_over(q, t, v_max).sum())
            row[f"{label}_largest"] = float(np.abs(np.diff(q, axis=0)).max())
            if isinstance(on, Retargeter):
                m = quality_metrics(on, kps, q)
                row[f"{label}_tip"], row[f"{label}_jitter"] = m["wrist_tip_error_mm"]["mean"], m["jitter"]
                row[f"{label}_lag"] = m["motion_lag_frames"]
        rows.append(row)
    if not args.markdown:
        print(json.dumps(rows, indent=1))
        return

    def q(r, key, fmt):
        return format(r[key], fmt) if key in r else "–"

    print(f"{len(kps)} frames of the shared recording at 30 fps, each config streamed as shipped, limits off → on:")
    print()
    print(table(
        ["config", "velocity limit rad/s", "steps above it", "largest step rad", "wrist→tip mean mm", "jitter rad",
         "motion lag frames"],
        [[r["config"], f"{r['velocity']:.2f}", f"{r['off_over']} → {r['on_over']}",
          f"{r['off_largest']:.3f} → {r['on_largest']:.3f}",
          f"{q(r, 'off_tip', '.1f')} → {q(r, 'on_tip', '.1f')}",
          f"{q(r, 'off_jitter', '.4f')} → {q(r, 'on_jitter', '.4f')}",
          f"{q(r, 'off_lag', '.2f')} → {q(r, 'on_lag', '.2f')}"] for r in rows],
    ))  # fmt: skip


if __name__ == "__main__":
    main()
