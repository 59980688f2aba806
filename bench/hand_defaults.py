"""The vector mapper's default smoothness and output filter, tried on every hand against dex-retargeting's
default output for that hand (its packaged vector config with its low-pass, bench/dex_side.py).

    .venv/bin/python bench/hand_defaults.py [--hands allegro,leap,inspire,ability,schunk_svh,shadow]
        [--urdf-dir DIR] [--smoothness 0.1,0.15] [--betas 0.35,0.45] [--min-cutoff 0.3] [--collisions]
        [--json OUT.json]

Ours is each hand's shipped config (bench/side_by_side.py's table of hands: the Allegro on the project's URDF, the
others on the file under ``--urdf-dir`` or ../shared/reference) with the code's default objective weights
(``tip_weight``, ``pair_weight``, ``w_s1``, ``w_s2``, in place of the LEAP config's paper weights), its own
β, and per row ``objective.smoothness`` and the One-Euro filter's ``beta`` / ``min_cutoff``. Each smoothness
is streamed once over the shared recording with the filter off; every filter of the grid is that raw stream
filtered afterwards, as ``retarget`` would (the filter acts on the output only). Figures
(``handretarget.quality.quality_metrics``, one forward kinematics for both libraries, our config's β): wrist→tip mean
/ p95
mm, jitter over the joints both drive, limit violations, motion lag, and with ``--collisions`` self-collision
frames (the PyBullet check of bench/side_by_side.py, the config's always-touching pairs left out); a row passes a
hand when its wrist→tip mean is within 1 mm of dex's, its jitter and motion lag no higher, it has no limit
violation and at least 99 % of its solves converged (collisions are shown, not judged).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from side_by_side import HANDS, RECORDING, collision_frames, dex, hand_urdf  # noqa: E402

from handretarget.cli.runs import run_stream  # noqa: E402
from handretarget.config import load_config  # noqa: E402
from handretarget.objective.params import ObjectiveParams  # noqa: E402
from handretarget.quality import LIMIT_SLACK, quality_metrics  # noqa: E402
from handretarget.retarget.filters import FilterParams, JointFilter  # noqa: E402
from handretarget.retarget.vector import Retargeter  # noqa: E402
from handretarget.retarget.vector_config import VectorConfig  # noqa: E402

TIP_SLACK_MM = 1.0  # the wrist→tip mean may be this much above dex's
DEFAULT_WEIGHTS = ("tip_weight", "pair_weight", "w_s1", "w_s2")


def figures(r: Retargeter, keypoints: np.ndarray, q: np.ndarray, both: list[int]) -> dict:
    m = quality_metrics(r, keypoints, q)
    qb, lower, upper = q[:, both], np.asarray(r.lower)[both], np.asarray(r.upper)[both]
    return {
        "tip_mean": m["wrist_tip_error_mm"]["mean"], "tip_p95": m["wrist_tip_error_mm"]["p95"],
        "jitter": float(np.abs(np.diff(qb, n=2, axis=0)).mean()),
        "limit_violations": int(((qb < lower - LIMIT_SLACK) | (qb > upper + LIMIT_SLACK)).sum()),
        "motion_lag": m["motion_lag_frames"],
    }  # fmt: skip


def filtered(q_raw: np.ndarray, params: FilterParams) -> np.ndarray:
    f = JointFilter(params)
    return np.stack([f(q) for q in q_raw])


def passes(row: dict, ref: dict) -> bool:
    return (row["tip_mean"] <= ref["tip_mean"] + TIP_SLACK_MM and row["jitter"] <= ref["jitter"]
            and row["motion_lag"] <= ref["motion_lag"] and row["limit_violations"] == 0
            and row["converged"] >= 0.99)  # fmt: skip


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",")]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--hands", default=",".join(HANDS), help="comma-separated, of " + ", ".join(HANDS))
    p.add_argument("--urdf-dir", type=Path, default=os.environ.get("HANDRETARGET_URDF_DIR"))
    p.add_argument("--smoothness", type=floats, default=[0.1, 0.15])
    p.add_argument("--betas", type=floats, default=[0.35, 0.45], help="One-Euro beta values")
    p.add_argument("--min-cutoff", type=float, default=0.3, help="One-Euro min_cutoff (Hz)")
    p.add_argument("--collisions", action="store_true", help="also count self-collision frames (slow)")
    p.add_argument("--json", type=Path)
    args = p.parse_args()
    torch.set_num_threads(2)
    with np.load(RECORDING) as d:
        keypoints = d["keypoints"]
    report: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.hands.split(","):
            hand = HANDS[name]
            urdf = hand_urdf(hand, args.urdf_dir)
            on = {"urdf": urdf} if hand.ours_on_urdf else {}
            base = load_config(VectorConfig, hand.config, **on)
            runs = dex(keypoints, Path(tmp), name, list(base.joint_names), args.urdf_dir)
            both = [i for i, joint in enumerate(base.joint_names) if joint in runs["vector"]["driven"]]
            r = Retargeter(base)
            ref = figures(r, keypoints, runs["vector_lowpass"]["qpos"], both)
            rows = {}
            defaults = {k: getattr(ObjectiveParams(), k) for k in DEFAULT_WEIGHTS}
            if args.collisions:
                ref["collision_frames"] = collision_frames(r, runs["vector_lowpass"]["qpos"], urdf)
            for s in args.smoothness:
                objective = base.objective.model_copy(update={"smoothness": s, **defaults}).model_dump()
                r = Retargeter(load_config(VectorConfig, hand.config, filter={"kind": "none"}, objective=objective,
                                           **on))  # fmt: skip
                print(f"hand_defaults: {name}, smoothness {s}", file=sys.stderr, flush=True)
                raw = run_stream(r, keypoints, frame="wrist")[0]
                for b in args.betas:
                    params = FilterParams(kind="one_euro", min_cutoff=args.min_cutoff, beta=b)
                    q = filtered(raw.qpos, params)
                    row = figures(r, keypoints, q, both) | {"converged": float(raw.converged.mean())}
                    if args.collisions:
                        row["collision_frames"] = collision_frames(r, q, urdf)
                    rows[f"s {s:g}, 1€ {args.min_cutoff:g}/{b:g}"] = row
            report[name] = {"dex": ref, "rows": rows}
    print(format_table(report))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


def format_table(report: dict) -> str:
    """One line per hand and row, dex's first; ✓ where the row passes the hand."""
    out = ["| hand | row | wrist→tip mean / p95 mm | jitter rad | limit viol. | motion lag | self-coll. frames "
           "| converged | passes |", "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, part in report.items():
        ref = part["dex"]
        out.append(f"| {name} | dex default | {ref['tip_mean']:.2f} / {ref['tip_p95']:.2f} | {ref['jitter']:.5f} | "
                   f"{ref['limit_violations']} | {ref['motion_lag']:.2f} | {ref.get('collision_frames', '—')} "
                   "| — | — |")  # fmt: skip
        for label, v in part["rows"].items():
            out.append(f"| {name} | {label} | {v['tip_mean']:.2f} / {v['tip_p95']:.2f} | {v['jitter']:.5f} | "
                       f"{v['limit_violations']} | {v['motion_lag']:.2f} | {v.get('collision_frames', '—')} | "
                       f"{100 * v['converged']:.1f} % | {'✓' if passes(v, ref) else '✗'} |")  # fmt: skip
    every = [label for label in next(iter(report.values()))["rows"]
             if all(passes(part["rows"][label], part["dex"]) for part in report.values())]  # fmt: skip
    out.append(f"\nrows passing every hand: {every or 'none'}")
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
