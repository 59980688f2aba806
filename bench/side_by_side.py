"""handretarget next to dex-retargeting 0.5.0 on the same keypoints, in the same run: speed and quality.

    bash bench/dex_setup.sh                              # once: dex-retargeting in bench/.venv-dex
    .venv/bin/python bench/side_by_side.py [--hand allegro|leap] [--rounds 3] [--json OUT.json]

``--hand allegro`` (the default): ours is models/allegro_right.yaml, dex-retargeting's its packaged Allegro
configs. ``--hand leap``: ours is models/leap_right.yaml with its ``urdf:`` pointed at the reference LEAP URDF,
dex-retargeting's its packaged ``leap_hand_right`` configs on that file; dex's joint columns are matched to
ours by name (its Pinocchio order lists each LEAP finger's "1" before its "0").

Inputs: ../shared/fixtures/human_hand_right_wrist_frame.npz (621 real frames, wrist frame) and the generated
sequences of fixtures/synthetic_sequences.npz (open/close, pinch, wave; wrist frame). Each round runs ours,
then dex-retargeting (bench/dex_side.py in its own venv: vector and DexPilot, low-pass on and off), so slow
spells of this shared machine hit both; the table gives the median over rounds of each round's p50/p99.

Ours: ``Retargeter.retarget`` streaming (warm-started, torch threads set to 2) and ``retarget_batch``
(frames/s, one call over the whole input, median of three: independent cold frames, and ``sequence=True``),
the same stream through dex-retargeting's low-pass (α 0.2, the ``ours lowpass`` row), and the offline
``retarget_batch(trajectory=True)`` (a smoothness term coupling neighbouring frames).
dex-retargeting has no batch call: its frames/s is 1000 / mean streaming ms. Quality, for every output with
one set of definitions (``app.quality.quality_metrics``):
|robot − target| of wrist→tip and thumb→finger lengths, where the target is 1.6 × the human length (and, for
a human pinch closing below 3 cm, the project's sigmoid-scaled length, which rewards closing the pinch);
pinch kept (human tips < 2 cm → robot tips < 2 cm); jitter mean |Δ²q|; joint-limit violations against the
URDF limits; self-collision frames from the PyBullet check on the reference URDF (its meshes); lag, the
delay in frames (``app.quality.lag_frames``: the shift k ≥ 0, refined below a frame, minimising the mean
squared difference between the output at t and a reference at t − k, all joints together) behind the same
library's per-frame solve: for ours the stream with neither output filter nor smoothness term, so both
delays count; for dex-retargeting's ``*_lowpass`` rows its raw run of the same mode (which keeps its own
``norm_delta`` pull toward the previous answer), so a raw row's lag is 0 by definition; motion lag, the
same shift of the robot's wrist→tip vectors behind their targets (β × the human's): one reference for every
row (``motion_lag_frames``). The length
target's scale is our config's β: 1.6 on the Allegro (dex-retargeting's scaling_factor too), 1.27 on the LEAP
(dex-retargeting's LEAP configs keep 1.6), and the lengths are ours: the vectors of our config.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from app.cli.runs import run_stream  # noqa: E402
from app.config import load_config  # noqa: E402
from app.quality import quality_metrics  # noqa: E402
from app.retarget.filters import FilterParams  # noqa: E402
from app.retarget.vector import Retargeter  # noqa: E402
from app.retarget.vector_config import VectorConfig  # noqa: E402

SHARED = REPO / ".." / "shared"
RECORDING = SHARED / "fixtures" / "human_hand_right_wrist_frame.npz"
REFERENCE_URDFS = {
    "allegro": SHARED / "reference" / "allegro_hand" / "allegro_hand_right.urdf",
    "leap": SHARED / "reference" / "leap_hand" / "leap_hand_right.urdf",
}
CONFIGS = {"allegro": "allegro_right", "leap": "leap_right"}
SYNTHETIC = REPO / "fixtures" / "synthetic_sequences.npz"
DEX_PYTHON = REPO / "bench" / ".venv-dex" / "bin" / "python"
DEX_MODES = ("vector", "vector_lowpass", "dexpilot", "dexpilot_lowpass")
DEX_LOW_PASS = 0.2  # the low_pass_alpha of dex-retargeting's packaged Allegro configs: y += 0.2·(x − y), as ours


def inputs() -> dict[str, np.ndarray]:
    with np.load(SYNTHETIC) as d:
        synthetic = np.concatenate([d[k] for k in ("open_close", "pinch", "wave")])
    with np.load(RECORDING) as d:
        return {"recording (621 real frames)": d["keypoints"], f"synthetic ({len(synthetic)} frames)": synthetic}


def ours(r: Retargeter, keypoints: np.ndarray) -> dict:
    r.retarget(keypoints[0], frame="wrist")  # warm-up: loads the compiled kernels of both paths
    r.retarget_batch(keypoints[:2], frame="wrist")
    stream, seconds = run_stream(r, keypoints, frame="wrist")
    r.retarget_batch(keypoints[:2], frame="wrist", sequence=True)

    def fps(**extra) -> float:  # as handretarget bench: the median of three
        runs = []
        for _ in range(3):
            start = time.perf_counter()
            r.retarget_batch(keypoints, frame="wrist", **extra)
            runs.append(time.perf_counter() - start)
        return len(keypoints) / float(np.median(runs))

    ms = seconds * 1e3
    return {
        "qpos": stream.qpos, "p50": np.percentile(ms, 50), "p99": np.percentile(ms, 99), "fps": fps(),
        "fps_sequence": fps(sequence=True),
    }  # fmt: skip


def ours_lowpass(r: Retargeter, keypoints: np.ndarray) -> dict[str, dict]:
    """Our stream through the same low-pass as dex-retargeting's ``*_lowpass`` rows (quality only)."""
    stream, seconds = run_stream(r, keypoints, frame="wrist")
    ms = seconds * 1e3
    return {"ours lowpass": {"qpos": stream.qpos, "p50": np.percentile(ms, 50), "p99": np.percentile(ms, 99)}}


def ours_trajectory(r: Retargeter, keypoints: np.ndarray) -> dict[str, dict]:
    """``retarget_batch(trajectory=True)``: the offline mode, its frames/s from one call after a warm-up."""
    r.retarget_batch(keypoints[:4], frame="wrist", trajectory=True)
    start = time.perf_counter()
    out = r.retarget_batch(keypoints, frame="wrist", trajectory=True)
    return {"ours trajectory": {"qpos": out.qpos, "fps": len(keypoints) / (time.perf_counter() - start)}}


def dex(keypoints: np.ndarray, workdir: Path, hand: str, joint_names: list[str]) -> dict[str, dict]:
    """dex-retargeting's runs, qpos columns in ``joint_names`` order (matched by name)."""
    src, out = workdir / "keypoints.npz", workdir / "dex.npz"
    np.savez(src, keypoints=keypoints)
    cmd = [str(DEX_PYTHON), str(REPO / "bench" / "dex_side.py"), "--out", str(out), "--keypoints", str(src)]
    subprocess.run([*cmd, "--hand", hand], check=True, stdout=subprocess.DEVNULL)
    with np.load(out) as d:
        dex_names = [str(n) for n in d["joint_names"]]
        if sorted(dex_names) != sorted(joint_names):
            sys.exit(f"side_by_side: dex-retargeting's joints {dex_names} are not ours {joint_names}")
        columns = [dex_names.index(name) for name in joint_names]
        runs = {}
        for mode in DEX_MODES:
            ms = d[f"{mode}_ms"]
            runs[mode] = {
                "qpos": d[f"{mode}_qpos"][:, columns], "p50": np.percentile(ms, 50), "p99": np.percentile(ms, 99),
                "fps": 1e3 / ms.mean(),
            }  # fmt: skip
        return runs


@contextlib.contextmanager
def _quiet_stdout():
    """PyBullet's C++ importer prints a warning per massless link of the reference URDF straight to fd 1."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def collision_frames(r: Retargeter, qpos: np.ndarray, reference_urdf: Path) -> int:
    from app.sim.check import check_trajectory

    lower = np.full(qpos.shape[1], -np.inf)  # limits are counted separately; here only the collisions matter
    with _quiet_stdout():
        report = check_trajectory(reference_urdf, r.joint_names, qpos, lower, -lower, r.config.sim)
    return report.summary()["self_collision_frames"]


def quality(r: Retargeter, keypoints: np.ndarray, qpos: np.ndarray, reference_urdf: Path, q_reference) -> dict:
    m = quality_metrics(r, keypoints, qpos, q_reference=q_reference)
    return {
        "wrist_tip_mm": (m["wrist_tip_error_mm"]["mean"], m["wrist_tip_error_mm"]["p95"]),
        "thumb_finger_mm": (m["thumb_finger_error_mm"]["mean"], m["thumb_finger_error_mm"]["p95"]),
        "pinch": m["pinch_preserved"],
        "jitter": m["jitter"],
        "limit_violations": m["limit_violations"],
        "self_collision_frames": collision_frames(r, qpos, reference_urdf),
        "lag_frames": m["lag_frames"],
        "motion_lag_frames": m["motion_lag_frames"],
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--hand", choices=sorted(CONFIGS), default="allegro", help="robot hand (default: allegro)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", type=Path, help="also write every figure here")
    args = p.parse_args()
    reference_urdf = REFERENCE_URDFS[args.hand]
    for need, how in ((RECORDING, "the shared recording"), (reference_urdf, "the reference URDF")):
        if not need.is_file():
            sys.exit(f"side_by_side: {how} is missing: {need}")
    if not DEX_PYTHON.is_file():
        sys.exit(f"side_by_side: {DEX_PYTHON} is missing; run: bash bench/dex_setup.sh")
    torch.set_num_threads(2)
    name = CONFIGS[args.hand]
    # The Allegro runs on the project's URDF (the reference serves the collision check); the LEAP config on
    # the reference itself, the same kinematics as urdf/leap_hand_right.urdf.
    on = {"urdf": reference_urdf} if args.hand == "leap" else {}
    r = Retargeter(load_config(VectorConfig, name, **on))
    lowpass = FilterParams(kind="lowpass", alpha=DEX_LOW_PASS)
    r_lowpass = Retargeter(load_config(VectorConfig, name, filter=lowpass, **on))
    alone = r.config.objective.model_copy(update={"smoothness": 0.0}).model_dump()
    r_alone = Retargeter(load_config(VectorConfig, name, filter=FilterParams(), objective=alone, **on))
    report = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, keypoints in inputs().items():
            rounds = []
            for i in range(args.rounds):
                print(f"side_by_side: {name}, round {i + 1}/{args.rounds}", file=sys.stderr, flush=True)
                rounds.append(
                    {
                        "ours": ours(r, keypoints), **ours_lowpass(r_lowpass, keypoints),
                        **ours_trajectory(r, keypoints), **dex(keypoints, Path(tmp), args.hand, r.joint_names),
                    }  # fmt: skip
                )
            last = rounds[-1]
            q_alone = run_stream(r_alone, keypoints, frame="wrist")[0].qpos
            reference = {"vector_lowpass": last["vector"]["qpos"], "dexpilot_lowpass": last["dexpilot"]["qpos"]}
            rows = {}
            for lib in rounds[0]:
                keys = [k for k in ("p50", "p99", "fps", "fps_sequence") if k in rounds[0][lib]]
                q_ref = reference.get(lib, last[lib]["qpos"] if lib in DEX_MODES else q_alone)
                rows[lib] = {k: float(np.median([rd[lib][k] for rd in rounds])) for k in keys} | quality(
                    r, keypoints, last[lib]["qpos"], reference_urdf, q_ref
                )
            report[name] = rows
    print(format_tables(report))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2, default=float))
    return 0


def _ms(v: dict, key: str) -> str:
    return f"{v[key]:.3f}" if key in v else "—"  # the trajectory mode does not stream


def _fps(v: dict) -> str:
    """Frames/s: independent frames, and (ours) the input as warm-started sequence runs."""
    if "fps" not in v:
        return "—"  # the low-passed stream: the same solves as ours
    return f"{v['fps']:,.0f}" + (f" / {v['fps_sequence']:,.0f}" if "fps_sequence" in v else "")


def format_tables(report: dict) -> str:
    out = []
    for name, rows in report.items():
        out += [
            f"\n{name}: median of rounds; quality of the last round",
            "",
            "| | stream p50 ms | p99 ms | batch frames/s (cold / sequence) | wrist→tip err mm (mean/p95) "
            "| thumb→finger err mm (mean/p95) | pinch kept | jitter rad | limit viol. | self-coll. frames "
            "| lag frames | motion lag frames |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for lib, v in rows.items():
            pinch = v["pinch"]
            kept = "—" if pinch["share"] is None else f"{100 * pinch['share']:.0f} % of {pinch['human_pinch_pairs']}"
            out.append(
                f"| {lib} | {_ms(v, 'p50')} | {_ms(v, 'p99')} | {_fps(v)} | {v['wrist_tip_mm'][0]:.1f} / "
                f"{v['wrist_tip_mm'][1]:.1f} | {v['thumb_finger_mm'][0]:.1f} / {v['thumb_finger_mm'][1]:.1f} | "
                f"{kept} | {v['jitter']:.4f} | {v['limit_violations']} | {v['self_collision_frames']} | "
                f"{v['lag_frames']:.2f} | {v['motion_lag_frames']:.2f} |"
            )
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
