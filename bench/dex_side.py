"""The dex-retargeting 0.5.0 half of the side-by-side benchmark: retarget a keypoint sequence to the Allegro
or the LEAP right hand with its vector and DexPilot optimizers, timing every call, and save what it produced.

    bash bench/dex_setup.sh                      # once: builds bench/.venv-dex
    bench/.venv-dex/bin/python bench/dex_side.py --out out/dex_side.npz [--hand allegro|leap] [--frames N]
        [--keypoints PATH.npz]

Runs in its own environment (dex-retargeting needs numpy >= 2, the project pins numpy < 2), so it imports
nothing from app/. The robot is ../shared/reference/allegro_hand/allegro_hand_right.urdf (``--hand allegro``,
the default) or ../shared/reference/leap_hand/leap_hand_right.urdf (``--hand leap``); the settings are
dex-retargeting's own packaged teleop configs (allegro_hand_right.yml, allegro_hand_right_dexpilot.yml;
leap_hand_right.yml, leap_hand_right_dexpilot.yml) with only urdf_path and low_pass_alpha overridden. Each
mode runs twice on a freshly built retargeter: raw (low-pass filter off) and `*_lowpass` (the config's
alpha). Timing covers `SeqRetargeting.retarget` alone, streaming and warm-started from the previous answer, as
dex-retargeting does by default. The filter acts on retarget()'s output only (the warm start stays
unfiltered), so `*_lowpass_qpos` is exactly the raw run's qpos low-passed, and its timings differ from the raw
run's by noise.

Input frame: dex-retargeting's example (example/vector_retargeting/single_hand_detector.py,
SingleHandDetector.detect) turns MediaPipe world landmarks into its MANO-convention operator frame with
`(p - p[0]) @ estimate_frame_from_hand_points(p) @ OPERATOR2MANO_RIGHT` before building the reference vectors
(detect_from_video.py: `joint_pos[task] - joint_pos[origin]`). to_operator_frame applies the same map; it is
idempotent, and the shared fixture is already in that frame, so there it rotates by ~0° (reported).

npz keys (R = vector, vector_lowpass, dexpilot, dexpilot_lowpass):
    R_qpos (T, 16) float64, rad, columns in joint_names order (the Allegro's joint_0.0 .. joint_15.0; the
        LEAP's "0" .. "15", which is not Pinocchio's order: the LEAP's chains list "1" before "0")
    R_ms (T,) float64, wall time of each retarget call
    joint_names (16,) str;  lowpass_alpha ( ) float;  summary_json ( ) str, the JSON printed to stdout
"""

import argparse
import contextlib
import importlib.metadata
import io
import json
import resource
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from dex_retargeting.constants import OPERATOR2MANO_RIGHT, HandType, RetargetingType, RobotName, get_default_config_path
from dex_retargeting.retargeting_config import RetargetingConfig

REPO = Path(__file__).resolve().parent.parent
REFERENCE = REPO.parent / "shared" / "reference"
FIXTURE = REPO.parent / "shared" / "fixtures" / "human_hand_right_wrist_frame.npz"
MODES = {"vector": RetargetingType.vector, "dexpilot": RetargetingType.dexpilot}


@dataclass(frozen=True)
class Hand:
    robot: RobotName
    urdf: Path
    joint_names: list[str]  # the order of the saved qpos columns
    wrist: str  # the origin link of dex-retargeting's vectors
    tips: dict[str, tuple[str, int]]  # fingertip check: robot tip link ↔ MediaPipe tip index, as in the vector config


HANDS = {
    "allegro": Hand(
        RobotName.allegro,
        REFERENCE / "allegro_hand" / "allegro_hand_right.urdf",
        [f"joint_{i}.0" for i in range(16)],
        "wrist",
        {"thumb": ("link_15.0_tip", 4), "index": ("link_3.0_tip", 8), "middle": ("link_7.0_tip", 12),
         "ring": ("link_11.0_tip", 16)},
    ),
    "leap": Hand(
        RobotName.leap,
        REFERENCE / "leap_hand" / "leap_hand_right.urdf",
        [str(i) for i in range(16)],
        "base",
        {"thumb": ("thumb_tip_head", 4), "index": ("index_tip_head", 8), "middle": ("middle_tip_head", 12),
         "ring": ("ring_tip_head", 16)},
    ),
}  # fmt: skip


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


def build(mode: str, hand: Hand, lowpass: bool):
    """A fresh SeqRetargeting from dex-retargeting's packaged right-hand config of `hand` for `mode`."""
    config_path = get_default_config_path(hand.robot, MODES[mode], HandType.right)
    # build() makes a filter only for 0 <= alpha <= 1, so -1 turns it off.
    override = {"urdf_path": str(hand.urdf)}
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
    if not hand.urdf.is_file():
        sys.exit(f"dex_side: {hand.urdf} not found; the benchmark needs the shared {args.hand} reference URDF")
    if not args.keypoints.is_file():
        sys.exit(f"dex_side: --keypoints {args.keypoints} not found")
    p_in = np.load(args.keypoints)["keypoints"][: args.frames].astype(np.float64)
    if p_in.ndim != 3 or p_in.shape[1:] != (21, 3) or len(p_in) == 0 or not np.isfinite(p_in).all():
        sys.exit(f"dex_side: keypoints must be finite (T, 21, 3) with T >= 1, got shape {p_in.shape}")
    p_op, reframe_deg = to_operator_frame(p_in)

    # torch's one-off start-up (first autograd call) is not charged to the first timed run.
    run(build("vector", hand, lowpass=False)[1], p_op[:1])

    out, runs = {"joint_names": np.array(hand.joint_names)}, {}
    for mode in MODES:
        for lowpass in (False, True):
            name = f"{mode}_lowpass" if lowpass else mode
            config, retargeting = build(mode, hand, lowpass)
            robot = retargeting.optimizer.robot
            qpos_pin, ms, failures = run(retargeting, p_op)
            to_urdf = [robot.dof_joint_names.index(j) for j in hand.joint_names]
            limits = robot.joint_limits[to_urdf]  # (16, 2) rad, from the URDF via pinocchio
            qpos = qpos_pin[:, to_urdf]
            out[f"{name}_qpos"], out[f"{name}_ms"] = qpos, ms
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
