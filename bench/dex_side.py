"""The dex-retargeting 0.5.0 half of the side-by-side benchmark: retarget a keypoint sequence to a right robot
hand with its vector and DexPilot optimizers, timing every call, and save what it produced.

    bash bench/dex_setup.sh                      # once: builds bench/.venv-dex
    bench/.venv-dex/bin/python bench/dex_side.py --out out/dex_side.npz
        [--hand allegro|leap|inspire|ability|schunk_svh|shadow] [--urdf-dir DIR] [--frames N]
        [--keypoints PATH.npz]

Runs in its own environment (dex-retargeting needs numpy >= 2, the project pins numpy < 2), so it imports
nothing from app/. The robot is ../shared/reference/allegro_hand/allegro_hand_right.urdf (``--hand allegro``,
the default) or ../shared/reference/leap_hand/leap_hand_right.urdf (``--hand leap``); the Inspire, Ability,
Schunk SVH (dex-retargeting's ``svh``) and Shadow hands come from the public dex-urdf collection, laid out as
its robots/hands (``DIR/inspire_hand/inspire_hand_right.urdf``, …): ``--urdf-dir DIR``, default the
environment's HANDRETARGET_URDF_DIR. The settings are dex-retargeting's own packaged teleop configs of the
hand (``<hand>_right.yml``, ``<hand>_right_dexpilot.yml``) with only urdf_path and low_pass_alpha overridden.
Each mode runs twice on a freshly built retargeter: raw (low-pass filter off) and `*_lowpass` (the config's
alpha). Timing covers `SeqRetargeting.retarget` alone, streaming and warm-started from the previous answer, as
dex-retargeting does by default. The filter acts on retarget()'s output only (the warm start stays
unfiltered), so `*_lowpass_qpos` is exactly the raw run's qpos low-passed, and its timings differ from the raw
run's by noise.

Joints: dex-retargeting's Pinocchio model lists every movable joint of the URDF as a degree of freedom, mimic
joints included; its optimizer drives the config's target_joint_names (every one of them when the config
gives none, as the Shadow's do: the wrist joints WRJ1, WRJ2 too), and retarget() fills each mimic joint in
from the joint it follows (its MimicJointKinematicAdaptor, the URDF's multiplier and offset). The saved qpos
holds every degree of freedom, mimic joints included; ``driven_joint_names`` says which the optimizer drives.

Input frame: dex-retargeting's example (example/vector_retargeting/single_hand_detector.py,
SingleHandDetector.detect) turns MediaPipe world landmarks into its MANO-convention operator frame with
`(p - p[0]) @ estimate_frame_from_hand_points(p) @ OPERATOR2MANO_RIGHT` before building the reference vectors
(detect_from_video.py: `joint_pos[task] - joint_pos[origin]`). to_operator_frame applies the same map; it is
idempotent, and the shared fixture is already in that frame, so there it rotates by ~0° (reported).

npz keys (R = vector, vector_lowpass, dexpilot, dexpilot_lowpass):
    R_qpos (T, J) float64, rad, columns in joint_names order (the Allegro's joint_0.0 .. joint_15.0; the
        LEAP's "0" .. "15", which is not Pinocchio's order: the LEAP's chains list "1" before "0"; the other
        hands' Pinocchio order)
    R_ms (T,) float64, wall time of each retarget call
    R_scaling ( ) float, the config's scaling_factor (β, human → robot)
    joint_names (J,) str;  driven_joint_names (D,) str;  lowpass_alpha ( ) float;
    summary_json ( ) str, the JSON printed to stdout
"""

import argparse
import contextlib
import importlib.metadata
import io
import json
import os
import resource
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from dex_retargeting.constants import OPERATOR2MANO_RIGHT, HandType, RetargetingType, RobotName, get_default_config_path
from dex_retargeting.retargeting_config import RetargetingConfig

REPO = Path(__file__).resolve().parent.parent
REFERENCE = REPO.parent / "shared" / "reference"  # laid out as dex-urdf's robots/hands
FIXTURE = REPO.parent / "shared" / "fixtures" / "human_hand_right_wrist_frame.npz"
MODES = {"vector": RetargetingType.vector, "dexpilot": RetargetingType.dexpilot}
FINGERS = ("thumb", "index", "middle", "ring", "little")


def _tips(*links: str) -> dict[str, tuple[str, int]]:
    """Tip links in FINGERS order (four: no little finger) → finger → (link, MediaPipe tip index)."""
    return {finger: (link, 4 + 4 * i) for i, (finger, link) in enumerate(zip(FINGERS, links, strict=False))}


@dataclass(frozen=True)
class Hand:
    robot: RobotName
    urdf: str  # under --urdf-dir, or under ../shared/reference where `reference`
    wrist: str  # the origin link of dex-retargeting's vectors
    tips: dict[str, tuple[str, int]]  # fingertip check: robot tip link ↔ MediaPipe tip index, as in the vector config
    joint_names: tuple[str, ...] | None = None  # the order of the saved qpos columns; None: Pinocchio's
    reference: bool = False


HANDS = {
    "allegro": Hand(
        RobotName.allegro, "allegro_hand/allegro_hand_right.urdf", "wrist",
        _tips("link_15.0_tip", "link_3.0_tip", "link_7.0_tip", "link_11.0_tip"),
        tuple(f"joint_{i}.0" for i in range(16)), reference=True,
    ),
    "leap": Hand(
        RobotName.leap, "leap_hand/leap_hand_right.urdf", "base",
        _tips("thumb_tip_head", "index_tip_head", "middle_tip_head", "ring_tip_head"),
        tuple(str(i) for i in range(16)), reference=True,
    ),
    "inspire": Hand(
        RobotName.inspire, "inspire_hand/inspire_hand_right.urdf", "base",
        _tips("thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"),
    ),
    "ability": Hand(
        RobotName.ability, "ability_hand/ability_hand_right.urdf", "base_link",
        _tips("thumb_tip", "index_tip", "middle_tip", "ring_tip", "pinky_tip"),
    ),
    "schunk_svh": Hand(
        RobotName.svh, "schunk_hand/schunk_svh_hand_right.urdf", "right_hand_base_link",
        _tips("thtip", "fftip", "mftip", "rftip", "lftip"),
    ),
    "shadow": Hand(
        RobotName.shadow, "shadow_hand/shadow_hand_right.urdf", "palm",
        _tips("thtip", "fftip", "mftip", "rftip", "lftip"),
    ),
}  # fmt: skip


def urdf_path(hand: Hand, urdf_dir: Path | None) -> Path:
    """The hand's URDF; exits naming the file expected where it is absent."""
    if hand.reference:
        path = REFERENCE / hand.urdf
        if not path.is_file():
            sys.exit(f"dex_side: {path} not found; the benchmark needs the shared reference URDF")
        return path
    if urdf_dir is None:
        sys.exit(f"dex_side: --urdf-dir (or HANDRETARGET_URDF_DIR) is needed: the folder holding {hand.urdf}, laid "
                 "out as dex-urdf's robots/hands")  # fmt: skip
    path = urdf_dir / hand.urdf
    if not path.is_file():
        sys.exit(f"dex_side: {path} not found; --urdf-dir must hold {hand.urdf} (dex-urdf's robots/hands layout)")
    return path


def to_operator_frame(p_in: np.ndarray) -> tuple[np.ndarray, float]:
    """p_in (T, 21, 3) m → (p_op (T, 21, 3) m in dex-retargeting's operator frame, largest rotation in degrees).

    The frame of estimate_frame_from_hand_points: x from the middle MCP to the wrist, made orthogonal to the
    normal n of the wrist/index-MCP/middle-MCP plane; z = x × n, with n's sign chosen so that z points from
    the middle MCP toward the index MCP. (dex-retargeting fits n by SVD; for three points that is the
    cross product up to sign, which the sign rule fixes.) Then OPERATOR2MANO_RIGHT permutes the axes.
    """
    p = p_in - p_in[:, :1]
    wrist, index_mcp, middle_mcp = p[:, 0], p[:, 5], p[:, 9]
    n = np.cross(index_mcp - wrist, middle_mcp - wrist)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    x = wrist - middle_mcp
    x -= (x * n).sum(-1, keepdims=True) * n
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    z = np.cross(x, n)
    flip = (z * (index_mcp - middle_mcp)).sum(-1) < 0
    n[flip] *= -1
    z[flip] *= -1
    R_in_op = np.stack([x, n, z], axis=-1) @ OPERATOR2MANO_RIGHT  # (T, 3, 3); rows p · R = coordinates in op
    cos = np.clip((np.trace(R_in_op, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    return p @ R_in_op, float(np.degrees(np.arccos(cos)).max())


def build(mode: str, hand: Hand, urdf: Path, lowpass: bool):
    """A fresh SeqRetargeting from dex-retargeting's packaged right-hand config of `hand` for `mode`, on `urdf`."""
    config_path = get_default_config_path(hand.robot, MODES[mode], HandType.right)
    # build() makes a filter only for 0 <= alpha <= 1, so -1 turns it off.
    override = {"urdf_path": str(urdf)}
    if not lowpass:
        override["low_pass_alpha"] = -1.0
    config = RetargetingConfig.load_from_file(config_path, override=override)
    return config, config.build()


def run(retargeting, p_op: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Stream p_op (T, 21, 3) through retarget() → (qpos (T, dof) in pinocchio order, ms (T,), failures).

    The optimizer prints (to stdout) and returns its warm start when nlopt raises; those lines are counted
    as failures and kept off stdout, which carries the JSON summary.
    """
    origin, task = retargeting.optimizer.target_link_human_indices
    qpos = np.empty((len(p_op), retargeting.optimizer.robot.dof))
    ms = np.empty(len(p_op))
    captured = io.StringIO()
    with contextlib.redirect_stdout(captured):
        for t, joint_pos in enumerate(p_op):
            ref_value = joint_pos[task] - joint_pos[origin]
            tic = time.perf_counter()
            qpos[t] = retargeting.retarget(ref_value)
            ms[t] = (time.perf_counter() - tic) * 1e3
    return qpos, ms, len(captured.getvalue().splitlines())


def tip_check(robot, hand: Hand, qpos_pin: np.ndarray, p_op: np.ndarray, scaling: float) -> dict:
    """Wrist→tip vectors of the robot vs `scaling` × the human's, both in the robot root frame as the
    vector objective compares them: per finger, median length ratio and mean vector error in mm."""
    tips = hand.tips
    wrist_id = robot.get_link_index(hand.wrist)
    tip_ids = [robot.get_link_index(link) for link, _ in tips.values()]
    v_robot = np.empty((len(qpos_pin), len(tips), 3))
    for t, q in enumerate(qpos_pin):
        robot.compute_forward_kinematics(q)
        p_wrist = robot.get_link_pose(wrist_id)[:3, 3]
        v_robot[t] = [robot.get_link_pose(i)[:3, 3] - p_wrist for i in tip_ids]
    v_human = scaling * (p_op[:, [k for _, k in tips.values()]] - p_op[:, :1])
    ratio = np.linalg.norm(v_robot, axis=-1) / np.linalg.norm(v_human, axis=-1)
    err_mm = np.linalg.norm(v_robot - v_human, axis=-1) * 1e3
    return {
        finger: {
            "len_ratio_p50": round(float(np.median(ratio[:, j])), 3),
            "vec_err_mm_mean": round(float(err_mm[:, j].mean()), 1),
        }
        for j, finger in enumerate(tips)
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="npz to write")
    parser.add_argument("--hand", choices=sorted(HANDS), default="allegro", help="robot hand (default: allegro)")
    parser.add_argument(
        "--urdf-dir",
        type=Path,
        default=os.environ.get("HANDRETARGET_URDF_DIR"),
        help="dex-urdf's robots/hands (or a folder laid out as it), for the hands not under ../shared/reference "
        "(default: env HANDRETARGET_URDF_DIR)",
    )
    parser.add_argument("--frames", type=int, default=None, help="use only the first N frames")
    parser.add_argument(
        "--keypoints",
        type=Path,
        default=FIXTURE,
        help="npz with `keypoints` (T, 21, 3) m, right hand, wrist frame (default: shared fixture)",
    )
    args = parser.parse_args()

    if args.frames is not None and args.frames < 1:
        sys.exit(f"dex_side: --frames must be >= 1, got {args.frames}")
    hand = HANDS[args.hand]
    urdf = urdf_path(hand, args.urdf_dir)  # argparse applies `type` to a string default too
    if not args.keypoints.is_file():
        sys.exit(f"dex_side: --keypoints {args.keypoints} not found")
    p_in = np.load(args.keypoints)["keypoints"][: args.frames].astype(np.float64)
    if p_in.ndim != 3 or p_in.shape[1:] != (21, 3) or len(p_in) == 0 or not np.isfinite(p_in).all():
        sys.exit(f"dex_side: keypoints must be finite (T, 21, 3) with T >= 1, got shape {p_in.shape}")
    p_op, reframe_deg = to_operator_frame(p_in)

    # torch's one-off start-up (first autograd call) is not charged to the first timed run.
    first = build("vector", hand, urdf, lowpass=False)[1]
    run(first, p_op[:1])
    joint_names = list(hand.joint_names or first.optimizer.robot.dof_joint_names)

    out, runs = {"joint_names": np.array(joint_names)}, {}
    for mode in MODES:
        for lowpass in (False, True):
            name = f"{mode}_lowpass" if lowpass else mode
            config, retargeting = build(mode, hand, urdf, lowpass)
            robot = retargeting.optimizer.robot
            qpos_pin, ms, failures = run(retargeting, p_op)
            to_urdf = [robot.dof_joint_names.index(j) for j in joint_names]
            limits = robot.joint_limits[to_urdf]  # (J, 2) rad, from the URDF via pinocchio
            qpos = qpos_pin[:, to_urdf]
            out[f"{name}_qpos"], out[f"{name}_ms"] = qpos, ms
            out[f"{name}_scaling"] = np.float64(config.scaling_factor)
            driven = out.setdefault("driven_joint_names", np.array(retargeting.optimizer.target_joint_names))
            if sorted(driven) != sorted(retargeting.optimizer.target_joint_names):
                sys.exit(f"dex_side: {mode} drives {retargeting.optimizer.target_joint_names}, vector {list(driven)}")
            if lowpass:
                out["lowpass_alpha"] = np.float64(config.low_pass_alpha)
            runs[name] = {
                "p50_ms": round(float(np.percentile(ms, 50)), 3),
                "p99_ms": round(float(np.percentile(ms, 99)), 3),
                "mean_ms": round(float(ms.mean()), 3),
                # No batch API in dex-retargeting: its throughput is the streaming loop's, 1000 / mean ms.
                "frames_per_s": round(1e3 / float(ms.mean()), 1),
                "solver_failures": failures,
                # Expect 1e-3 here: Optimizer.set_joint_limit widens nlopt's bounds by epsilon = 1e-3 rad.
                "limit_violation_max_rad": float(np.maximum(limits[:, 0] - qpos, qpos - limits[:, 1]).max(initial=0)),
                "tips_vs_scaled_human": tip_check(robot, hand, qpos_pin, p_op, config.scaling_factor),
            }

    versions = {pkg: importlib.metadata.version(pkg) for pkg in ("dex-retargeting", "torch", "numpy", "pin", "nlopt")}
    summary = {
        "hand": args.hand,
        "urdf": str(urdf),
        "keypoints": str(args.keypoints),
        "frames": len(p_op),
        "input_reframe_max_deg": round(reframe_deg, 6),
        "lowpass_alpha": float(out["lowpass_alpha"]),
        "versions": versions,
        "runs": runs,
        "peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),  # Linux: KiB
    }
    out["summary_json"] = np.array(json.dumps(summary))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, **out)
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
