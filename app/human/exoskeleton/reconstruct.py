"""Exoskeleton frames → the operator's joint angles: the fingertip poses in the device frame {W}, through each
finger's calibrated base frame, into the finger IK; ring and little (not tracked) follow another finger.
The fingertip poses go on in the auxiliary frame {B3}, the calibrated middle finger's base
(``handretarget.human.tip_poses``); ring and little there are the parametric hand's, at the angles they follow, sized
by the calibrated middle finger.

A frame is three fingertip poses ^W T_EE (thumb, index, middle), as 4×4 matrices or as position + quaternion
(x, y, z, qw, qx, qy, qz; metres, scalar first). Rotations must be orthonormal within ``ROTATION_TOL``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numba as nb
import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.calibration import TRACKED, Calibration
from handretarget.human.exoskeleton.finger import FingerLengths, NoiseModel, inverse
from handretarget.human.hand_model import FINGERS, HandShape, HumanHandModel
from handretarget.human.state import HandState
from handretarget.human.tip_poses import tip_poses

ROTATION_TOL = 1e-3  # max |RᵀR − I| of a measured rotation: a pose off by more is not a rotation
MAX_COORDINATE_M = 10.0


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions, scalar first → (..., 3, 3)."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ], -1).reshape(*q.shape[:-1], 3, 3)  # fmt: skip


def read_poses(poses, name: str = "poses") -> tuple[np.ndarray, bool]:
    """(3, 4, 4) / (T, 3, 4, 4) matrices or (3, 7) / (T, 3, 7) position + quaternion → ((T, 3, 4, 4), single);
    InvalidInput naming the frame and the problem."""
    try:
        p = np.asarray(poses, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{name}: not a numeric array ({exc})") from None
    single = p.ndim in (2, 3) and p.shape[0] == len(TRACKED) and p.shape[-1] in (4, 7) and p.ndim == (
        3 if p.shape[-1] == 4 else 2
    )
    p = p[None] if single else p
    if p.ndim == 3 and p.shape[1:] == (len(TRACKED), 7):
        if not np.isfinite(p).all():
            raise InvalidInput(f"{name}: NaN or inf")
        norm = np.linalg.norm(p[..., 3:], axis=-1)
        if np.abs(norm - 1.0).max() > ROTATION_TOL:
            raise InvalidInput(f"{name}: quaternions must have unit norm (within {ROTATION_TOL}); got {norm.ravel()}")
        T = np.zeros((*p.shape[:2], 4, 4))
        T[..., :3, :3] = _quat_matrix(p[..., 3:] / norm[..., None])
        T[..., :3, 3] = p[..., :3]
        T[..., 3, 3] = 1.0
        p = T
    if p.ndim != 4 or p.shape[1:] != (len(TRACKED), 4, 4) or len(p) == 0:
        raise InvalidInput(
            f"{name}: expected {len(TRACKED)} fingertip poses ({', '.join(TRACKED)}) per frame as 4×4 matrices or "
            f"(x, y, z, qw, qx, qy, qz), got shape {np.shape(poses)}"
        )
    problem, t, k, off = _first_problem(np.ascontiguousarray(p), MAX_COORDINATE_M, ROTATION_TOL)
    if problem == _NOT_FINITE:
        raise InvalidInput(f"{name}: frame {t} holds NaN or inf")
    if problem == _TOO_FAR:
        raise InvalidInput(f"{name}: positions must be metres within ±{MAX_COORDINATE_M:g}")
    if problem == _NOT_RIGID:
        raise InvalidInput(
            f"{name}: frame {t}, {TRACKED[k]}: not a rigid pose (rotation off orthonormal by {off:.2e}, "
            f"tolerance {ROTATION_TOL}; bottom row must be 0 0 0 1)"
        )
    return p, single


_FINE, _NOT_FINITE, _TOO_FAR, _NOT_RIGID = 0, 1, 2, 3


@nb.njit(cache=True, nogil=True)
def _first_problem(p: np.ndarray, max_coordinate: float, tol: float) -> tuple[int, int, int, float]:
    """The first problem of poses (T, F, 4, 4), in the order they are reported — any NaN or inf, then a
    coordinate beyond ±max_coordinate, then a pose that is not rigid (|RᵀR − I| > tol, a reflection, or a
    bottom row other than 0 0 0 1) — as (kind, frame, finger, how far off orthonormal). One pass: a stream
    checks every frame, and a dozen NumPy calls cost more than the frame's IK."""
    T, F = p.shape[0], p.shape[1]
    for t in range(T):
        for k in range(F):
            for i in range(4):
                for j in range(4):
                    if not np.isfinite(p[t, k, i, j]):
                        return _NOT_FINITE, t, k, 0.0
    for t in range(T):
        for k in range(F):
            for i in range(3):
                if abs(p[t, k, i, 3]) > max_coordinate:
                    return _TOO_FAR, t, k, 0.0
    for t in range(T):
        for k in range(F):
            R = p[t, k, :3, :3]
            off = 0.0
            for a in range(3):
                for b in range(3):
                    dot = R[0, a] * R[0, b] + R[1, a] * R[1, b] + R[2, a] * R[2, b]
                    off = max(off, abs(dot - (1.0 if a == b else 0.0)))
            det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1]) - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
                   + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))  # fmt: skip
            bottom = max(abs(p[t, k, 3, 0]), abs(p[t, k, 3, 1]), abs(p[t, k, 3, 2]), abs(p[t, k, 3, 3] - 1.0))
            if off > tol or det < 0.0 or bottom > 1e-9:
                return _NOT_RIGID, t, k, off
    return _FINE, 0, 0, 0.0


@dataclass(frozen=True)
class Reconstruction:
    """T frames of the operator's joint angles and what the IK said of each tracked finger."""

    joint_angles: np.ndarray  # (T, 20) rad, handretarget.human.hand_model.JOINT_NAMES order
    reachable: np.ndarray  # (T, 3) bool, thumb / index / middle
    error_m: np.ndarray  # (T, 3)
    consistent: np.ndarray  # (T, 3) bool: the fused IK's two PIP estimates agreed (finger.FingerIK)


class Reconstructor:
    """One operator's calibration and what the untracked fingers follow (a tracked digit, or "rest": zeros).
    ``noise``: the measurement model of the fused IK (``handretarget.human.exoskeleton.finger.inverse``); None gives
    the closed form alone."""

    def __init__(
        self,
        calibration: Calibration,
        follow: Mapping[str, str] | None = None,
        side: Literal["right", "left"] = "right",
        noise: NoiseModel | None = NoiseModel(),  # noqa: B008 (frozen, shared safely)
    ):
        self.calibration, self.side, self.noise = calibration, side, noise
        self.follow = {"ring": "middle", "little": "middle"} if follow is None else dict(follow)
        for digit, leader in self.follow.items():
            if digit not in FINGERS or digit in TRACKED:
                raise InvalidInput(f"follow: {digit!r} is not an untracked finger (ring, little)")
            if leader not in (*TRACKED, "rest"):
                raise InvalidInput(f"follow.{digit}: {leader!r} is not one of {[*TRACKED, 'rest']}")
        fingers = [calibration.fingers[d] for d in TRACKED]
        self._T_B_W = np.stack([np.linalg.inv(f.T_W_B) for f in fingers])  # (3, 4, 4)
        self._T_aux_W = self._T_B_W[TRACKED.index("middle")]
        self._lengths = [f.lengths for f in fingers]
        self._model = HumanHandModel(HandShape(side=side))
        # the operator's size, for the untracked tips in {B3}: the calibrated middle finger over the model's
        self._size = calibration.fingers["middle"].lengths.total / self._model.segment_lengths[2].sum()
        # each of the 20 joint columns: which tracked finger's θ it takes (−1: zero)
        source = [d if d in TRACKED else self.follow.get(d, "rest") for d in FINGERS]
        self._columns = np.array([TRACKED.index(s) if s in TRACKED else -1 for s in source])
        self._one_frame = self._ik_lengths(1)  # a stream's every call

    def _ik_lengths(self, frames: int) -> FingerLengths:
        """The three fingers' lengths as (frames · 3,) rows, frame-major, for one IK call over all of them."""
        def row(name):
            return np.tile([getattr(f, name) for f in self._lengths], frames)

        return FingerLengths(row("d1"), row("d2"), row("d3"), row("kappa"))

    def joint_angles(self, poses) -> Reconstruction:
        """^W T_EE of thumb, index, middle (see ``read_poses``) → the 20 joint angles per frame."""
        return self._solve(read_poses(poses)[0])

    def _solve(self, T_W_EE: np.ndarray) -> Reconstruction:
        T = len(T_W_EE)
        lengths = self._one_frame if T == 1 else self._ik_lengths(T)
        ik = inverse((self._T_B_W @ T_W_EE).reshape(-1, 4, 4), lengths, self.noise)
        theta = ik.theta.reshape(T, len(TRACKED), 4)
        q = np.where(self._columns[None, :, None] >= 0, theta[:, self._columns.clip(0)], 0.0).reshape(T, -1)
        return Reconstruction(
            q, ik.reachable.reshape(T, -1), ik.error_m.reshape(T, -1), ik.consistent.reshape(T, -1)
        )

    def reconstruct(self, poses) -> tuple[Reconstruction, HandState]:
        """Exoskeleton frames → the reconstruction and the HandState of an exoskeleton input: the fingertip
        poses in {B3}, the joint angles, and the keypoints the parametric hand makes of them (a nominal hand:
        the keypoints carry the posture, not the operator's size)."""
        T_W_EE, single = read_poses(poses)
        out = self._solve(T_W_EE)
        clipped = self._model.clip(out.joint_angles)
        keypoints = self._model.keypoints(clipped)
        T_aux_tips = tip_poses(keypoints, clipped, self.side)
        T_aux_tips[..., :3, 3] *= self._size
        T_aux_tips[:, [FINGERS.index(d) for d in TRACKED]] = self._T_aux_W @ T_W_EE  # measured, where tracked
        return out, HandState(self.side, keypoints, out.joint_angles, T_aux_tips, single)

    def state(self, poses) -> HandState:
        """Exoskeleton frames → their HandState (see ``reconstruct``)."""
        return self.reconstruct(poses)[1]
