"""Where the wrist→tip length error comes from: targets the robot cannot reach, or postures traded for others.

    .venv/bin/python bench/wrist_tip_reach.py [--tip 1 8]

Each finger's reachable wrist→tip lengths, [min, max] over 20,000 random in-limit postures (seed 0; the
straight finger, q = 0, is the longest), against its target β·‖human wrist→tip‖ (the quality metric's, β 1.6)
on the shared recording. A target outside the range costs at least its distance to the range, whatever the
solver does ("unreachable"); the rest of the error is the solver's choice. Printed per output (our stream
with the wrist→tip weights given, filter off; dex-retargeting's vector mode, raw and low-passed): the mean
error, its unreachable floor, and on reachable targets the mean error and the mean signed error (robot −
target: negative means the finger is more curled than the human's) per finger.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from default_sweep import raw_stream, weighted  # noqa: E402
from side_by_side import RECORDING, dex  # noqa: E402

from handretarget.retarget.vector import Retargeter  # noqa: E402


def lengths(r: Retargeter, q: np.ndarray, idx: list[int]) -> np.ndarray:
    with torch.no_grad():
        v = torch.as_tensor(r.objective.robot_vectors(torch.as_tensor(q, dtype=r.dtype, device=r.device)))
    return torch.linalg.vector_norm(v, dim=-1).double().cpu().numpy()[:, idx]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tip", type=float, nargs="*", default=[1.0, 8.0], help="our wrist→tip weights to run")
    args = p.parse_args()
    torch.set_num_threads(2)
    r = Retargeter.load("allegro_right")
    vectors = r.config.vectors
    idx = [i for i, v in enumerate(vectors) if v.wrist_to_fingertip]
    names = [vectors[i].name for i in idx]
    rng = np.random.default_rng(0)
    q_rand = rng.uniform(r.lower, r.upper, size=(20000, len(r.joint_names)))
    reach = lengths(r, np.vstack([np.zeros((1, q_rand.shape[1])), q_rand]), idx)
    lo, hi = reach.min(0), reach.max(0)
    with np.load(RECORDING) as d:
        kp = d["keypoints"]
    with torch.no_grad():
        q0 = torch.zeros(len(kp), len(r.joint_names), dtype=r.dtype)
        targets = r.targets(torch.as_tensor(kp, dtype=r.dtype), q0)
    target = torch.linalg.vector_norm(torch.as_tensor(targets.target), dim=-1).double().cpu().numpy()[:, idx]
    floor = np.maximum(target - hi, 0) + np.maximum(lo - target, 0)
    reachable = floor == 0
    print("finger | reach min–max mm | q=0 mm | target mean mm | targets beyond reach")
    at_zero = lengths(r, np.zeros((1, len(r.joint_names))), idx)[0]
    for j, n in enumerate(names):
        print(f"{n} | {1e3 * lo[j]:.0f}–{1e3 * hi[j]:.0f} | {1e3 * at_zero[j]:.0f} | {1e3 * target[:, j].mean():.0f} | "
              f"{100 * (1 - reachable[:, j].mean()):.0f} %")  # fmt: skip

    # the paper's objective (pair weight 1, w_s1 200, smoothness 0.03) with the wrist→tip vectors weighted w
    outputs = {f"ours, wrist→tip ×{w:g}": raw_stream(weighted("allegro_right", w, 1.0, 0.03, 1.0, 200.0), kp)
               for w in args.tip}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        runs = dex(kp, Path(tmp), "allegro", r.joint_names)
    outputs |= {"dex vector": runs["vector"]["qpos"], "dex vector_lowpass": runs["vector_lowpass"]["qpos"]}
    print("\noutput | mean error mm | unreachable floor mm | error on reachable mm | signed on reachable mm")
    for name, q in outputs.items():
        signed = lengths(r, q, idx) - target
        err = np.abs(signed)
        per = " / ".join(f"{1e3 * signed[:, j][reachable[:, j]].mean():+.0f}" for j in range(len(idx)))
        print(f"{name} | {1e3 * err.mean():.1f} | {1e3 * floor.mean():.1f} | {1e3 * err[reachable].mean():.1f} | {per}")
    print("(fingers: " + ", ".join(names) + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
