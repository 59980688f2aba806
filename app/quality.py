"""How well a joint trajectory reproduces the human hand, measured with the retargeter's own objective terms.

Errors compare vector *lengths*: ‖r_i(q)‖ against the target length ‖f(d_i)·r̂*_i‖, i.e. what the objective
asked for after the β scaling and the pinch sigmoid, not the raw human length. Directions are left out: the
angle term of the objective already weighs them, and a length error in millimetres is what a grasp notices.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from handretarget.errors import InvalidInput
from handretarget.human.keypoints import as_keypoints

if TYPE_CHECKING:
    from handretarget.retarget.vector import Retargeter

PINCH_DISTANCE_M = 0.02  # a human pair closer than this is a pinch; the robot pair must close below it too
LIMIT_SLACK = 1e-9  # rad: the solver's projection may land a rounding error outside a limit
MAX_LAG_FRAMES = 30  # 1 s at 30 fps: a filter that lags more than that is not a streaming filter


def _numpy(x):
    """Tensors (any device) to numpy; anything else as it is, for ``as_keypoints`` to judge."""
    return x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x


def _error_stats(err_m: torch.Tensor) -> dict[str, float | None]:
    """(T, V) length errors in metres → mean and p95 in mm; None when there is no such vector."""
    if err_m.numel() == 0:
        return {"mean": None, "p95": None}
    mm = err_m.flatten().numpy() * 1e3
    return {"mean": float(mm.mean()), "p95": float(np.percentile(mm, 95))}


def lag_frames(qpos, q_reference, max_lag: int = MAX_LAG_FRAMES) -> float | None:
    """The delay k ≥ 0, in frames, that best aligns ``qpos`` (T, N) with ``q_reference`` (T, N): the shift
    minimising the mean over t ≥ k of ‖qpos[t] − q_reference[t − k]‖², all joints together, refined below a
    frame by a parabola through the best shift and its neighbours (the neighbour at −1 included, so a lag
    under half a frame is not read as 0). The reference is what the output would be without its filter (the
    same library's unfiltered per-frame solve), so the figure is the filter's delay on this motion; an EMA of
    weight α delays a slow signal by (1 − α)/α frames. None for fewer than 3 frames or a still reference.
    """
    q, ref = np.asarray(_numpy(qpos), dtype=np.float64), np.asarray(_numpy(q_reference), dtype=np.float64)
    if q.shape != ref.shape:
        raise InvalidInput(f"q_reference: expected shape {q.shape} to match qpos, got {ref.shape}")
    T = q.shape[0]
    K = min(max_lag, T - 2)
    if K < 1 or np.ptp(ref, axis=0).max() == 0:
        return None
    shifts = np.arange(-1, K + 1)
    mse = np.array([
        ((q[k:] - ref[: T - k]) ** 2).mean() if k >= 0 else ((q[:k] - ref[-k:]) ** 2).mean() for k in shifts
    ])  # fmt: skip
    i = 1 + int(np.argmin(mse[1:]))  # the best k ≥ 0
    if i + 1 >= len(mse):
        return float(shifts[i])
    a, b, c = mse[i - 1], mse[i], mse[i + 1]
    curve = a - 2 * b + c
    offset = 0.5 * (a - c) / curve if curve > 0 else 0.0
    return float(max(0.0, shifts[i] + offset))


def quality_metrics(retargeter: Retargeter, p_wrist_keypoints, qpos, q_reference=None) -> dict:
    """p_wrist_keypoints: (T, 21, 3) metres, human wrist frame. qpos: (T, N) rad, joint_names order.
    Either may be numpy, a list or a tensor. q_reference: (T, N), the same library's unfiltered output;
    given, the result also holds ``lag_frames`` (see ``lag_frames``). ``motion_lag_frames`` is the delay
    against the human motion itself: ``lag_frames`` of the robot's wrist→tip vectors (T, 3·tips) against
    their targets (β × the human's), a reference that is the same for any library or filter.

    Returns plain floats and ints (JSON-ready); ``jitter`` is None for fewer than 3 frames and
    ``pinch_preserved.share`` is None when the human never pinches.
    """
    r = retargeter
    p, _ = as_keypoints(_numpy(p_wrist_keypoints), "p_wrist_keypoints")
    q = np.asarray(_numpy(qpos), dtype=np.float64)
    N = len(r.joint_names)
    if q.ndim == 1:
        q = q[None]
    if q.shape != (p.shape[0], N):
        raise InvalidInput(f"qpos: expected shape ({p.shape[0]}, {N}) to match the keypoints, got {q.shape}")
    if not np.isfinite(q).all():
        raise InvalidInput("qpos: holds NaN or inf")

    with torch.no_grad():
        q_t = torch.as_tensor(q, dtype=r.dtype, device=r.device)
        targets = r.targets(torch.as_tensor(p, dtype=r.dtype, device=r.device), torch.zeros_like(q_t))
        r_robot = torch.as_tensor(r.objective.robot_vectors(q_t))  # (T, V, 3); as_tensor: numpy is fine too
        r_target = torch.as_tensor(targets.target)
        len_robot = torch.linalg.vector_norm(r_robot, dim=-1).double().cpu()  # (T, V)
        len_target = torch.linalg.vector_norm(r_target, dim=-1).double().cpu()
        d_human = torch.as_tensor(targets.human_distance).double().cpu()
    err = (len_robot - len_target).abs()

    vectors = r.config.vectors
    wrist_tip = [i for i, v in enumerate(vectors) if v.wrist_to_fingertip]
    s1 = [i for i, v in enumerate(vectors) if v.group == "s1"]

    human_pinch = d_human[:, s1] < PINCH_DISTANCE_M
    n_pinch = int(human_pinch.sum())
    robot_pinch = len_robot[:, s1] < PINCH_DISTANCE_M
    share = float((robot_pinch & human_pinch).sum()) / n_pinch if n_pinch else None

    lower, upper = r.lower, r.upper
    outside = (q < lower - LIMIT_SLACK) | (q > upper + LIMIT_SLACK)
    jitter = float(np.abs(np.diff(q, n=2, axis=0)).mean()) if q.shape[0] >= 3 else None
    metrics = {
        "frames": int(q.shape[0]),
        "wrist_tip_error_mm": _error_stats(err[:, wrist_tip]),
        "thumb_finger_error_mm": _error_stats(err[:, s1]),
        "pinch_preserved": {"share": share, "human_pinch_pairs": n_pinch},
        "jitter": jitter,
        "limit_violations": int(outside.sum()),
        "motion_lag_frames": lag_frames(
            r_robot[:, wrist_tip].flatten(1).double().cpu().numpy(),
            r_target[:, wrist_tip].flatten(1).double().cpu().numpy(),
        ),
    }
    if q_reference is not None:
        metrics["lag_frames"] = lag_frames(q, q_reference)
    return metrics
