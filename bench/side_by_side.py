"""handretarget next to dex-retargeting 0.5.0 on the same keypoints, in the same run: speed and quality.

    bash bench/dex_setup.sh                              # once: dex-retargeting in bench/.venv-dex
    .venv/bin/python bench/side_by_side.py [--hand allegro|leap|inspire|ability|schunk_svh|shadow]
        [--urdf-dir DIR] [--config NAME_OR_PATH] [--rounds 3] [--json OUT.json] [--markdown]

``--hand allegro`` (the default): ours is models/allegro_right.yaml, dex-retargeting's its packaged Allegro
configs. ``--hand leap``: ours is models/leap_right.yaml with its ``urdf:`` pointed at the reference LEAP URDF,
dex-retargeting's its packaged ``leap_hand_right`` configs on that file. ``--hand inspire|ability|schunk_svh|
shadow``: the right hands of the public dex-urdf collection, which the project does not ship: ``--urdf-dir``
(default: env HANDRETARGET_URDF_DIR) is a folder laid out as its robots/hands (e.g.
``DIR/schunk_hand/schunk_svh_hand_right.urdf``); ours is the shipped config (``inspire_right``, …) with its
``urdf:`` pointed there, dex-retargeting's its packaged teleop configs (``schunk_svh_hand_right.yml`` and
``…_dexpilot.yml``, …) on the same file. ``--config`` replaces our config (its ``urdf:`` pointed at the same
file, except on the Allegro, which runs on the project's URDF).

Joints: dex's columns are matched to ours by name (its Pinocchio order lists each LEAP finger's "1" before its
"0"). Its mimic joints (Inspire, Ability, Schunk SVH) are in its output, filled in from the joint they follow;
ours are not columns but follow theirs in our kinematics, by the same URDF multipliers. Every quality figure
is over the joints both libraries drive: ours' joint_names that dex's config drives (all of them on these
hands); a joint dex drives and ours holds (the Shadow's WRJ1, WRJ2) is left out, i.e. at 0 in the one
forward kinematics both outputs go through.

Inputs: ../shared/fixtures/human_hand_right_wrist_frame.npz (621 real frames, wrist frame) and the generated
sequences of fixtures/synthetic_sequences.npz (open/close, pinch, wave; wrist frame). Each round runs ours,
then dex-retargeting (bench/dex_side.py in its own venv: vector and DexPilot, low-pass on and off), so slow
spells of this shared machine hit both; the table gives the median over rounds of each round's p50/p99.

Ours: ``Retargeter.retarget`` streaming (warm-started, torch threads set to 2) and ``retarget_batch``
(frames/s, one call over the whole input, median of three: independent cold frames, and ``sequence=True``),
the same stream through dex-retargeting's low-pass (α 0.2, the ``ours lowpass`` row), and the offline
``retarget_batch(trajectory=True)`` (a smoothness term coupling neighbouring frames); the caption gives the
share of their frames whose solve converged.
dex-retargeting has no batch call: its frames/s is 1000 / mean streaming ms. Quality, for every output with
one set of definitions and one forward kinematics (``handretarget.quality.quality_metrics`` with our config):
|robot − target| of wrist→tip and thumb→finger lengths, where the target is β × the human length (and, for
a human pinch closing below 3 cm, the project's sigmoid-scaled length, which rewards closing the pinch);
pinch kept (human tips < 2 cm → robot tips < 2 cm); jitter mean |Δ²q|; joint-limit violations against the
URDF limits (ours narrows a joint's where a mimic joint following it would leave its own; dex's NLopt widens
its bounds by 1e-3 rad, so its output may sit that far outside); self-collision frames from the PyBullet
check on the hand's URDF with its meshes (the reference URDF on the Allegro too; the config's ``sim``
settings, so its always-touching pairs are left out for both); lag, the
delay in frames (``handretarget.quality.lag_frames``: the shift k ≥ 0, refined below a frame, minimising the mean
squared difference between the output at t and a reference at t − k, all joints together) behind the same
library's per-frame solve: for ours the stream with neither output filter nor smoothness term, so both
delays count; for dex-retargeting's ``*_lowpass`` rows its raw run of the same mode (which keeps its own
``norm_delta`` pull toward the previous answer), so a raw row's lag is 0 by definition; motion lag, the
same shift of the robot's wrist→tip vectors behind their targets (β × the human's): one reference for every
row (``motion_lag_frames``). The length target's scale β is our config's for every row (1.6 on the Allegro,
dex-retargeting's scaling_factor too; 1.27 on the LEAP, where dex's configs keep 1.6; ours estimated from the
hand's size elsewhere); the caption prints dex-retargeting's beside it, and the lengths are ours: the
vectors of our config.

``vector_lowpass limited`` is dex-retargeting's default output passed through our command limits (the
joints' velocity and acceleration limits every stream of ours keeps; quality only): like for like with ours,
which is limited. ``--markdown`` adds the machine, date and load of the run above the tables and, below
them, ours against every dex-retargeting mode on the first input, figure by figure (docs/benchmarks.md
pastes it); the limited default is a column there, not counted in "ours better than".
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from handretarget.cli.markdown import Machine, table  # noqa: E402
from handretarget.cli.runs import run_stream  # noqa: E402
from handretarget.config import load_config  # noqa: E402
from handretarget.quality import LIMIT_SLACK, lag_frames, quality_metrics  # noqa: E402
from handretarget.retarget.filters import FilterParams  # noqa: E402
from handretarget.retarget.vector import Retargeter  # noqa: E402
from handretarget.retarget.vector_config import VectorConfig  # noqa: E402

SHARED = REPO / ".." / "shared"
RECORDING = SHARED / "fixtures" / "human_hand_right_wrist_frame.npz"


@dataclass(frozen=True)
class Hand:
    config: str  # ours: models/<config>.yaml
    urdf: str  # under --urdf-dir (dex-urdf's robots/hands layout), or under ../shared/reference where `reference`
    reference: bool = False
    ours_on_urdf: bool = True  # False: ours on its config's own URDF (the project's), the file for the check only


HANDS = {
    "allegro": Hand("allegro_right", "allegro_hand/allegro_hand_right.urdf", reference=True, ours_on_urdf=False),
    "leap": Hand("leap_right", "leap_hand/leap_hand_right.urdf", reference=True),
    "inspire": Hand("inspire_right", "inspire_hand/inspire_hand_right.urdf"),
    "ability": Hand("ability_right", "ability_hand/ability_hand_right.urdf"),
    "schunk_svh": Hand("schunk_svh_right", "schunk_hand/schunk_svh_hand_right.urdf"),
    "shadow": Hand("shadow_right", "shadow_hand/shadow_hand_right.urdf"),
}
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
        "fps_sequence": fps(sequence=True), "converged": stream.converged.mean(),
    }  # fmt: skip


def ours_lowpass(r: Retargeter, keypoints: np.ndarray) -> dict[str, dict]:
    """Our stream through the same low-pass as dex-retargeting's ``*_lowpass`` rows (quality only)."""
    stream, seconds = run_stream(r, keypoints, frame="wrist")
    ms = seconds * 1e3
    return {
        "ours lowpass": {
            "qpos": stream.qpos, "p50": np.percentile(ms, 50), "p99": np.percentile(ms, 99),
            "converged": stream.converged.mean(),
        }
    }  # fmt: skip


def ours_trajectory(r: Retargeter, keypoints: np.ndarray) -> dict[str, dict]:
    """``retarget_batch(trajectory=True)``: the offline mode, its frames/s from one call after a warm-up."""
    r.retarget_batch(keypoints[:4], frame="wrist", trajectory=True)
    start = time.perf_counter()
    out = r.retarget_batch(keypoints, frame="wrist", trajectory=True)
    fps = len(keypoints) / (time.perf_counter() - start)
    return {"ours trajectory": {"qpos": out.qpos, "fps": fps, "converged": out.converged.mean()}}


def hand_urdf(hand: Hand, urdf_dir: Path | None) -> Path:
    """The hand's URDF; exits naming the file expected where it is absent."""
    if hand.reference:
        path = SHARED / "reference" / hand.urdf
        how = "the reference URDF"
    elif urdf_dir is None:
        sys.exit(f"side_by_side: --urdf-dir (or HANDRETARGET_URDF_DIR) is needed: the folder holding {hand.urdf}, "
                 "laid out as dex-urdf's robots/hands")  # fmt: skip
    else:
        path, how = urdf_dir / hand.urdf, f"--urdf-dir's {hand.urdf} (dex-urdf's robots/hands layout)"
    if not path.is_file():
        sys.exit(f"side_by_side: {how} is missing: {path}")
    return path


def dex(
    keypoints: np.ndarray, workdir: Path, hand: str, joint_names: list[str], urdf_dir: Path | None = None
) -> dict[str, dict]:
    """dex-retargeting's runs, qpos columns in ``joint_names`` order (matched by name); ``driven``: the joints
    its optimizer drives (the others of its output are mimic joints, or held)."""
    src, out = workdir / "keypoints.npz", workdir / "dex.npz"
    np.savez(src, keypoints=keypoints)
    cmd = [str(DEX_PYTHON), str(REPO / "bench" / "dex_side.py"), "--out", str(out), "--keypoints", str(src)]
    on = [] if urdf_dir is None else ["--urdf-dir", str(urdf_dir)]
    subprocess.run([*cmd, "--hand", hand, *on], check=True, stdout=subprocess.DEVNULL)
    with np.load(out) as d:
        dex_names = [str(n) for n in d["joint_names"]]
        missing = [n for n in joint_names if n not in dex_names]
        if missing:
            sys.exit(f"side_by_side: our joints {missing} are not among dex-retargeting's {dex_names}")
        columns = [dex_names.index(name) for name in joint_names]
        runs = {}
        for mode in DEX_MODES:
            ms = d[f"{mode}_ms"]
            runs[mode] = {
                "qpos": d[f"{mode}_qpos"][:, columns], "p50": np.percentile(ms, 50), "p99": np.percentile(ms, 99),
                "fps": 1e3 / ms.mean(), "beta": float(d[f"{mode}_scaling"]),
                "driven": [str(n) for n in d["driven_joint_names"]],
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


def collision_frames(r: Retargeter, qpos: np.ndarray, urdf: Path) -> int:
    from handretarget.sim.check import check_trajectory

    lower = np.full(qpos.shape[1], -np.inf)  # limits are counted separately; here only the collisions matter
    held = {"held": r.config.held} if "held" in inspect.signature(check_trajectory).parameters else {}
    with _quiet_stdout():
        report = check_trajectory(urdf, r.joint_names, qpos, lower, -lower, r.config.sim, **held)
    return report.summary()["self_collision_frames"]


def quality(r: Retargeter, keypoints: np.ndarray, qpos: np.ndarray, urdf: Path, q_reference, both: list) -> dict:
    """The figures of one output (T, N), in ``r.joint_names`` order; the joint-space ones over the columns
    ``both`` (the joints both libraries drive)."""
    m = quality_metrics(r, keypoints, qpos)
    q, lower, upper = qpos[:, both], np.asarray(r.lower)[both], np.asarray(r.upper)[both]
    return {
        "wrist_tip_mm": (m["wrist_tip_error_mm"]["mean"], m["wrist_tip_error_mm"]["p95"]),
        "thumb_finger_mm": (m["thumb_finger_error_mm"]["mean"], m["thumb_finger_error_mm"]["p95"]),
        "pinch": m["pinch_preserved"],
        "jitter": float(np.abs(np.diff(q, n=2, axis=0)).mean()),  # as quality_metrics, over `both`
        "limit_violations": int(((q < lower - LIMIT_SLACK) | (q > upper + LIMIT_SLACK)).sum()),
        "self_collision_frames": collision_frames(r, qpos, urdf),
        "lag_frames": lag_frames(q, q_reference[:, both]),
        "motion_lag_frames": m["motion_lag_frames"],
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--hand", choices=sorted(HANDS), default="allegro", help="robot hand (default: allegro)")
    p.add_argument(
        "--urdf-dir", type=Path, default=os.environ.get("HANDRETARGET_URDF_DIR"),
        help="dex-urdf's robots/hands, or a folder laid out as it: the URDF of every hand but the Allegro and the "
        "LEAP (default: env HANDRETARGET_URDF_DIR)",
    )  # fmt: skip
    p.add_argument("--config", help="our config, a name in models/ or a YAML path (default: the hand's shipped one)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", type=Path, help="also write every figure here")
    p.add_argument("--markdown", action="store_true", help="add the machine line and ours against each dex mode")
    args = p.parse_args()
    machine = Machine()
    hand = HANDS[args.hand]
    urdf = hand_urdf(hand, args.urdf_dir)  # argparse applies `type` to a string default too
    if not RECORDING.is_file():
        sys.exit(f"side_by_side: the shared recording is missing: {RECORDING}")
    if not DEX_PYTHON.is_file():
        sys.exit(f"side_by_side: {DEX_PYTHON} is missing; run: bash bench/dex_setup.sh")
    torch.set_num_threads(2)
    name = args.config or hand.config
    on = {"urdf": urdf} if hand.ours_on_urdf else {}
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
                row = {"ours": ours(r, keypoints), **ours_lowpass(r_lowpass, keypoints)}
                row |= ours_trajectory(r, keypoints)
                runs = dex(keypoints, Path(tmp), args.hand, r.joint_names, args.urdf_dir)
                rounds.append(row | runs | {LIMITED: {"qpos": limited(r, runs[DEX_DEFAULT]["qpos"])}})
            both = [i for i, joint in enumerate(r.joint_names) if joint in rounds[0]["vector"]["driven"]]
            last = rounds[-1]
            q_alone = run_stream(r_alone, keypoints, frame="wrist")[0].qpos
            reference = {"vector_lowpass": last["vector"]["qpos"], "dexpilot_lowpass": last["dexpilot"]["qpos"],
                         LIMITED: last["vector"]["qpos"]}  # fmt: skip
            rows = {}
            for lib in rounds[0]:
                keys = [k for k in ("p50", "p99", "fps", "fps_sequence", "converged", "beta") if k in rounds[0][lib]]
                q_ref = reference.get(lib, last[lib]["qpos"] if lib in DEX_MODES else q_alone)
                rows[lib] = {k: float(np.median([rd[lib][k] for rd in rounds])) for k in keys} | quality(
                    r, keypoints, last[lib]["qpos"], urdf, q_ref, both
                )
            report[name] = {"beta_ours": r.config.objective.beta, "joints_compared": len(both), "rows": rows}
    print(format_markdown(report, machine) if args.markdown else format_tables(report))
    if args.json:
        args.json.write_text(json.dumps(report, indent=2, default=float))
    return 0


def limited(r: Retargeter, qpos: np.ndarray) -> np.ndarray:
    """(T, N) commands through our command limiter (``r``'s velocity and acceleration limits), a frame at 30 fps
    apart as our streams of these inputs are: what a robot given dex-retargeting's output could follow."""
    limiter = r.limiter()
    if limiter is None:
        return qpos
    return np.stack([limiter(q, k / 30) for k, q in enumerate(qpos)])


def _ms(v: dict, key: str) -> str:
    return f"{v[key]:.3f}" if key in v else "—"  # the trajectory mode does not stream


def _fps(v: dict) -> str:
    """Frames/s: independent frames, and (ours) the input as warm-started sequence runs."""
    if "fps" not in v:
        return "—"  # the low-passed stream: the same solves as ours
    return f"{v['fps']:,.0f}" + (f" / {v['fps_sequence']:,.0f}" if "fps_sequence" in v else "")


def _caption(part: dict) -> str:
    """β of both libraries (the length target is ours), our converged shares, the joints compared."""
    rows = part["rows"]
    dex_beta = "/".join(sorted({f"{rows[m]['beta']:g}" for m in DEX_MODES}))
    converged = ", ".join(f"{lib} {100 * v['converged']:.1f} %" for lib, v in rows.items() if "converged" in v)
    return (f"β (human → robot): ours {part['beta_ours']:g}, dex-retargeting {dex_beta}; converged: {converged}; "
            f"{part['joints_compared']} joints compared")  # fmt: skip


def format_tables(report: dict) -> str:
    out = []
    for name, part in report.items():
        rows = part["rows"]
        out += [
            f"\n{name}: median of rounds; quality of the last round",
            _caption(part),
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


def format_markdown(report: dict, machine: Machine) -> str:
    """What docs/benchmarks.md pastes: the machine line, the tables, ours against each dex-retargeting mode."""
    return f"{machine.line(torch.get_num_threads())}\n{format_tables(report)}\n\n{format_against(report)}"


AGAINST = (  # (figure, how to read it from a row, its format, True where higher is better)
    ("stream p50 ms", lambda v: v.get("p50"), ".3f", False),
    ("stream p99 ms", lambda v: v.get("p99"), ".3f", False),
    ("batch frames/s (ours: sequence)", lambda v: v.get("fps_sequence", v.get("fps")), ",.0f", True),
    ("wrist→tip err mean mm", lambda v: v["wrist_tip_mm"][0], ".1f", False),
    ("wrist→tip err p95 mm", lambda v: v["wrist_tip_mm"][1], ".2f", False),
    ("thumb→finger err mean mm", lambda v: v["thumb_finger_mm"][0], ".1f", False),
    ("pinch kept %", lambda v: None if v["pinch"]["share"] is None else 100 * v["pinch"]["share"], ".0f", True),
    ("jitter rad", lambda v: v["jitter"], ".5f", False),
    ("limit viol.", lambda v: v["limit_violations"], "d", False),
    ("self-coll. frames", lambda v: v["self_collision_frames"], "d", False),
    ("motion lag frames", lambda v: v["motion_lag_frames"], ".2f", False),
)
DEX_DEFAULT = "vector_lowpass"  # what a dex-retargeting user gets from its packaged configs
LIMITED = f"{DEX_DEFAULT} limited"  # its output through our command limits, which it does not apply itself


def format_against(report: dict) -> str:
    """``ours`` against each dex-retargeting mode on the first input, a figure at a time: the modes it beats
    (strictly: a tie is not a win), compared unrounded. Ratios come from one run, so a loaded machine slows
    both sides."""
    name, part = next(iter(report.items()))
    rows = part["rows"]
    lines = []
    for figure, read, spec, higher in AGAINST:
        ours_v, dex_v = read(rows["ours"]), {m: read(rows[m]) for m in DEX_MODES}
        limited_v = read(rows[LIMITED]) if LIMITED in rows else None
        beaten = [m for m, x in dex_v.items() if ours_v is not None and x is not None and (
            ours_v > x if higher else ours_v < x)]  # fmt: skip
        default = dex_v[DEX_DEFAULT]
        ratio = "" if ours_v is None or not default else f" ({ours_v / default:.3g}× its default)"
        verdict = "every mode" if len(beaten) == len(DEX_MODES) else ", ".join(beaten) or "none"
        cells = ["—" if x is None else format(x, spec) for x in (ours_v, *dex_v.values(), limited_v)]
        lines.append([figure, *cells, verdict + ratio])
    header = ["", "ours", *DEX_MODES, LIMITED, "ours better than"]
    return f"Ours against dex-retargeting, {name}, the same run:\n\n{table(header, lines)}"


if __name__ == "__main__":
    sys.exit(main())
