"""Which default streaming settings beat dex-retargeting's default (vector + low-pass α 0.2) on every metric.

    .venv/bin/python bench/default_sweep.py [--collisions] [--json OUT.json]

For each objective setting (wrist→tip and finger→finger factors, wrist→PIP/DIP weight, pinch weight,
smoothness) our stream is solved once per input with the filter off (the filter acts on the output only, so
every filter of the grid is that raw stream filtered afterwards, as ``retarget`` would, at its assumed 30 Hz).
Each filtered output is scored with ``handretarget.quality.quality_metrics`` against the same length targets (the
shipped config's β 1.6, also dex-retargeting's scaling), its lag measured against the same weights' stream
with neither filter nor smoothness term (frames solved alone, warm-started), so the smoothness term's own
delay counts too; dex-retargeting's default output (its packaged Allegro config, low-pass 0.2,
bench/dex_side.py) against its own raw run, which keeps its ``norm_delta`` pull. That lag ("lag") is strict on
ours and is reported; the one a row must not exceed ("mlag", ``motion_lag_frames``) is measured against the
human motion itself (the wrist→tip targets), the same reference for both libraries.

Inputs: the shared recording (right hand), its mirror image as a left hand (y negated in the wrist frame,
``allegro_left``), the generated sequences, and with ``--video OUT.npz`` a recording made here with
``handretarget video`` (its MediaPipe world landmarks read into the wrist frame by our estimator, not the
shared recording's). dex-retargeting runs only on the right-hand inputs: it maps a left hand into the same
MANO frame before retargeting, so the mirror image's dex figures are the original's.
A row "wins" when on every input it is at least as good as dex on every metric: wrist→tip mean and p95,
thumb→finger mean and p95, pinch share, jitter, limit violations, lag behind the human motion and (with
``--collisions``, the slow PyBullet check on the reference URDFs, for every row: keep the grid small)
self-collision frames.

    .venv/bin/python bench/default_sweep.py --tip 16 --pair 0.25 --smoothness 0.03 --filters "1€ 0.5/0.3"
        --collisions        # one row; --filters takes "lowpass A", "2× lowpass A", "1€ MIN_CUTOFF/BETA[/D]"
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from side_by_side import RECORDING, SHARED, SYNTHETIC, collision_frames, dex  # noqa: E402

from handretarget.config import load_config  # noqa: E402
from handretarget.human.wrist_frame import read_hand_state  # noqa: E402
from handretarget.quality import lag_frames, quality_metrics  # noqa: E402
from handretarget.retarget.filters import FilterParams, JointFilter  # noqa: E402
from handretarget.retarget.vector import Retargeter  # noqa: E402
from handretarget.retarget.vector_config import VectorConfig  # noqa: E402

MIRROR_Y = np.array([1.0, -1.0, 1.0])  # a right hand in its wrist frame, mirrored: a left hand in its own
REFERENCE = SHARED / "reference" / "allegro_hand"
TIP_WEIGHTS = (1.0, 4.0, 8.0, 16.0)
JOINT_WEIGHTS = (1.0, 0.25)  # wrist→PIP / DIP / thumb MCP / IP
SMOOTHNESS = (0.03, 0.01, 0.003)
FILTERS = {
    "none": FilterParams(),
    **{f"lowpass {a}": FilterParams(kind="lowpass", alpha=a) for a in (0.2, 0.25, 0.3, 0.4)},
    **{
        f"1€ {c}/{b}": FilterParams(kind="one_euro", min_cutoff=c, beta=b)
        for c, b in itertools.product((0.25, 0.5, 1.0, 2.0), (0.3, 1.0, 3.0))
    },
    **{f"2× lowpass {a}": (FilterParams(kind="lowpass", alpha=a),) * 2 for a in (0.4, 0.5, 0.6)},
}


def parse_filter(name: str) -> FilterParams | tuple[FilterParams, ...]:
    """A row name of FILTERS, or one like it: "lowpass A", "2× lowpass A", "1€ MIN_CUTOFF/BETA[/D_CUTOFF]", or
    several joined by " + " (a cascade)."""
    if name in FILTERS:
        return FILTERS[name]
    if " + " in name:  # a cascade, first filter first
        return tuple(f for part in name.split(" + ") for f in _as_tuple(parse_filter(part)))
    kind, _, value = name.rpartition(" ")
    if kind == "1€":
        c, b, *d = (float(x) for x in value.split("/"))
        return FilterParams(kind="one_euro", min_cutoff=c, beta=b, **({"d_cutoff": d[0]} if d else {}))
    if kind in ("lowpass", "2× lowpass"):
        one = FilterParams(kind="lowpass", alpha=float(value))
        return one if kind == "lowpass" else (one, one)
    sys.exit(f"default_sweep: unknown filter {name!r}; e.g. {sorted(FILTERS)}")


def _as_tuple(f: FilterParams | tuple[FilterParams, ...]) -> tuple[FilterParams, ...]:
    return f if isinstance(f, tuple) else (f,)


def inputs(video: Path | None = None) -> dict[str, tuple[str, np.ndarray]]:
    """name → (config, keypoints (T, 21, 3) wrist frame). ``video``: a ``handretarget video --keypoints-only``
    output (a right hand), read into the wrist frame as the streaming path reads world landmarks."""
    with np.load(SYNTHETIC) as d:
        synthetic = np.concatenate([d[k] for k in ("open_close", "pinch", "wave")])
    with np.load(RECORDING) as d:
        rec = d["keypoints"]
    out = {"recording": ("allegro_right", rec), "mirrored (left)": ("allegro_left", rec * MIRROR_Y),
           "synthetic": ("allegro_right", synthetic)}  # fmt: skip
    if video is not None:
        with np.load(video) as d:
            world = d["keypoints_world"][d["detected"]]
        out["own video"] = ("allegro_right", read_hand_state(world, "right").p_wrist_keypoints)
    return out


def weighted(
    name: str, tip: float, joint: float, smoothness: float, pair: float = 1.0, w_s1: float | None = None
) -> Retargeter:
    """``name``'s config with the objective's ``tip_weight`` (wrist→tip vectors) and ``pair_weight`` (s1, s2)
    set to ``tip`` and ``pair``, the other wrist→joint vectors' weights to ``joint``, its smoothness set, and
    (``w_s1``) the pinch weights w_s1 and w_s2 set, w_s2 = 2·w_s1 as in the code defaults (None: the config's)."""
    base = load_config(VectorConfig, name)
    wrist = base.wrist_link
    vectors = []
    for v in base.vectors:
        w = joint if v.links[0] == wrist and not v.wrist_to_fingertip else v.weight
        vectors.append(v.model_dump() | {"weight": w})
    update = {"smoothness": smoothness, "tip_weight": tip, "pair_weight": pair}
    update |= {} if w_s1 is None else {"w_s1": w_s1, "w_s2": 2 * w_s1}
    objective = base.objective.model_copy(update=update)
    return Retargeter(load_config(VectorConfig, name, vectors=vectors, objective=objective.model_dump()))


def raw_stream(r: Retargeter, keypoints: np.ndarray) -> np.ndarray:
    r.reset()
    return np.stack([r.retarget(p, frame="wrist").qpos_raw for p in keypoints]).astype(np.float64)


def filtered(q_raw: np.ndarray, params: FilterParams | tuple[FilterParams, ...]) -> np.ndarray:
    """The raw stream through one filter, or through several in a row (a cascade)."""
    for one in _as_tuple(params):
        f = JointFilter(one)
        q_raw = np.stack([f(q) for q in q_raw])
    return q_raw


def score(r_eval: Retargeter, keypoints, q, q_raw) -> dict:
    m = quality_metrics(r_eval, keypoints, q, q_reference=q_raw)
    return {
        "wt": m["wrist_tip_error_mm"]["mean"], "wt95": m["wrist_tip_error_mm"]["p95"],
        "tf": m["thumb_finger_error_mm"]["mean"], "tf95": m["thumb_finger_error_mm"]["p95"],
        "pinch": m["pinch_preserved"]["share"] or 0.0, "jitter": m["jitter"], "limits": m["limit_violations"],
        "lag": m["lag_frames"] or 0.0, "mlag": m["motion_lag_frames"] or 0.0,
    }  # fmt: skip


LOWER_IS_BETTER = ("wt", "wt95", "tf", "tf95", "jitter", "limits", "mlag", "coll")


def beats(ours: dict, theirs: dict) -> list[str]:
    """The metrics on which ``ours`` is worse than ``theirs``."""
    worse = [k for k in LOWER_IS_BETTER if k in ours and k in theirs and ours[k] > theirs[k] + 1e-12]
    return worse + (["pinch"] if ours["pinch"] < theirs["pinch"] - 1e-12 else [])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--collisions", action="store_true", help="PyBullet self-collision frames too (slow: small grids)")
    p.add_argument("--tip", type=float, nargs="*", default=TIP_WEIGHTS, help="tip_weight: factor on wrist→tip")
    p.add_argument("--joint", type=float, nargs="*", default=JOINT_WEIGHTS)
    p.add_argument("--smoothness", type=float, nargs="*", default=SMOOTHNESS)
    p.add_argument("--pair", type=float, nargs="*", default=(1.0,), help="pair_weight: factor on the s1 / s2 vectors")
    p.add_argument("--w-s1", type=float, nargs="*", default=(None,),
                   help="pinch weight w_s1 (w_s2 = 2·w_s1; default: the config's)")  # fmt: skip
    p.add_argument("--filters", nargs="*", help="names of FILTERS to try (default: all)")
    p.add_argument("--video", type=Path, help="a `handretarget video --keypoints-only` output: one more input")
    p.add_argument("--json", type=Path)
    args = p.parse_args()
    torch.set_num_threads(2)
    data = inputs(args.video)
    evaluators = {n: Retargeter.load(n) for n in ("allegro_right", "allegro_left")}
    urdfs = {n: REFERENCE / f"{n.replace('allegro', 'allegro_hand')}.urdf" for n in evaluators}
    theirs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in [n for n in data if n != "mirrored (left)"]:
            config, kp = data[name]
            r_eval = evaluators[config]
            runs = dex(kp, Path(tmp), "allegro", r_eval.joint_names)
            theirs[name] = score(r_eval, kp, runs["vector_lowpass"]["qpos"], runs["vector"]["qpos"])
            theirs[name]["coll"] = collision_frames(r_eval, runs["vector_lowpass"]["qpos"], urdfs[config])
    theirs["mirrored (left)"] = theirs["recording"]
    print("dex vector_lowpass:", json.dumps(theirs), file=sys.stderr)

    rows = []
    filters = {k: parse_filter(k) for k in args.filters} if args.filters else FILTERS
    for tip, joint, s, pair, ws1 in itertools.product(args.tip, args.joint, args.smoothness, args.pair, args.w_s1):
        raw, alone = {}, {}
        for name, (config, kp) in data.items():
            raw[name] = raw_stream(weighted(config, tip, joint, s, pair, ws1), kp)
            alone[name] = raw[name] if s == 0 else raw_stream(weighted(config, tip, joint, 0.0, pair, ws1), kp)
        for fname, fp in filters.items():
            row = {"tip": tip, "joint": joint, "smoothness": s, "pair": pair, "w_s1": ws1, "filter": fname,
                   "inputs": {}, "worse": []}  # fmt: skip
            for name, (config, kp) in data.items():
                q = filtered(raw[name], fp)
                sc = score(evaluators[config], kp, q, alone[name])
                sc["filter_lag"] = lag_frames(q, raw[name]) or 0.0  # the filter's delay alone, for comparison
                row["inputs"][name] = sc
                row["worse"] += [f"{k}@{name[:3]}" for k in beats(sc, theirs[name])]
            if args.collisions:
                for name, (config, _) in data.items():
                    q = filtered(raw[name], fp)
                    sc = row["inputs"][name]
                    sc["coll"] = collision_frames(evaluators[config], q, urdfs[config])
                    row["worse"] += [f"coll@{name[:3]}" for k in beats(sc, theirs[name]) if k == "coll"]
            rows.append(row)
            print(format_row(row), flush=True)
    print("\ndex vector_lowpass:", " ".join(f"{n}: {_fmt(v)}" for n, v in theirs.items()))
    if args.json:
        args.json.write_text(json.dumps({"dex": theirs, "ours": rows}, indent=1))
    return 0


def _fmt(sc: dict) -> str:
    coll = f" coll {sc['coll']}" if "coll" in sc else ""
    return (f"wt {sc['wt']:.1f}/{sc['wt95']:.1f} tf {sc['tf']:.1f}/{sc['tf95']:.1f} pinch {sc['pinch']:.2f} "
            f"jit {sc['jitter']:.5f} lim {sc['limits']} lag {sc['lag']:.2f} mlag {sc['mlag']:.2f}{coll}")  # fmt: skip


def format_row(row: dict) -> str:
    ws1 = "" if row["w_s1"] is None else f" w_s1 {row['w_s1']:g}"
    head = (f"tip ×{row['tip']:g} joint ×{row['joint']:g} pair ×{row['pair']:g}{ws1} s {row['smoothness']:g} "
            f"{row['filter']}")  # fmt: skip
    body = " | ".join(f"{n[:3]}: {_fmt(sc)}" for n, sc in row["inputs"].items())
    return f"{head} | {body} | worse: {','.join(row['worse']) or 'NONE'}"


if __name__ == "__main__":
    sys.exit(main())
