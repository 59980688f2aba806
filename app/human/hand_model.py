"""A parametric human hand: joint angles → MediaPipe-order keypoints in the wrist frame.

It exists to make ground truth: test fixtures whose joint angles are known, and later grasp demonstrations.
Realism is anthropometric (bone proportions, joint ranges), not a surface model: there are no collisions, so
a fist may let the thumb pass through the index finger.

Wrist frame: origin at the wrist keypoint; z toward the middle MCP (keypoint 9 lies on +z for every pose);
x the palm normal out of the palm (flexing a finger moves its tip toward +x); y = z × x, so for a right hand
the thumb/index side is +y. A left hand is the exact mirror image (y negated) of the right hand with the same
joint angles; its joint rotations are mirrored too, so positive abduction still means "toward the thumb".

Kinematics, the same chain for all five digits (thumb, index, middle, ring, little):
    base (fixed in the palm) → abduction (about the digit's flexion direction) → 3 parallel flexion joints.
For a finger these are MCP, PIP, DIP; positive abduction turns it toward the thumb side, positive flexion
toward the palm. The thumb is simplified to the same chain: thumb_cmc_abd (positive lifts the thumb out of
the palm, palmar abduction), then thumb_cmc_flex, thumb_mcp, thumb_ip about one shared axis. The real CMC is
a saddle with skewed axes and the thumb pronates as it opposes; here that pronation is fixed in the thumb's
base frame (its flexion plane is turned 60° from "toward the palm" to "across the palm"), which is enough for
the thumb and index tips to meet in a pinch. The thumb IP is not coupled (it has its own flexor, FPL); the
finger DIPs are, by ``couple`` (q_dip = dip_coupling · q_pip), but ``keypoints`` uses the 20 angles it is
given, so callers with a 16-DoF hand pass ``couple(q)``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import root

from handretarget.errors import InvalidInput, RetargetError

FINGERS = ("thumb", "index", "middle", "ring", "little")
N_JOINTS = 20
N_KEYPOINTS = 21
JOINT_NAMES: tuple[str, ...] = (
    "thumb_cmc_abd", "thumb_cmc_flex", "thumb_mcp", "thumb_ip",
    *(f"{f}_{j}" for f in FINGERS[1:] for j in ("abd", "mcp", "pip", "dip")),
)  # fmt: skip
TIP_KEYPOINTS = (4, 8, 12, 16, 20)
_PIP = np.array([6, 10, 14, 18])  # joint columns of the finger PIPs; each DIP is the next column
_DIP = _PIP + 1

# Bone lengths (mm): Buryanov A. & Kotiuk V., "Proportions of hand segments", Int. J. Morphol. 28(3):755-758,
# 2010, radiographs of 66 adults, mean values. Per digit: proximal, middle, distal phalanx (thumb: metacarpal,
# proximal, distal). The distal segment adds the fingertip pulp reported there (index 3.8, middle 4.0, ring
# 4.0, little 3.7, thumb 5.7 mm) because MediaPipe's tip keypoint lies on the skin, not on the bone.
_BK_SEGMENTS_MM = np.array([
    [46.2, 31.6, 21.7 + 5.7],  # thumb
    [39.8, 22.4, 15.8 + 3.8],  # index
    [44.6, 26.3, 17.4 + 4.0],  # middle
    [41.4, 25.7, 17.3 + 4.0],  # ring
    [32.7, 18.1, 16.0 + 3.7],  # little
])  # fmt: skip
# B&K give bone lengths, not a hand length. 187 mm is the hand length for which the middle ray's phalanges
# (92.3 mm) leave 0.506 of it for wrist → middle MCP, as in the reference recording (median 0.508 over 621
# frames of shared/fixtures/human_hand_right_wrist_frame.npz); the ratios below are therefore also the
# ratios of hand length (wrist to middle fingertip).
_BK_HAND_LENGTH_MM = 187.0
SEGMENT_RATIOS = _BK_SEGMENTS_MM / _BK_HAND_LENGTH_MM  # (5, 3), fraction of hand length
_MIDDLE_MCP_Z = 1.0 - SEGMENT_RATIOS[2].sum()  # so that a straight middle finger ends at exactly hand_length

# Base points (fraction of hand length), right hand: the finger MCPs and the thumb CMC keypoint, y and z from
# the recording's medians, rounded. All four MCPs are put on x = 0 (a flat palm, where the recording has the
# ring/little MCPs 0.05 L / 0.09 L palmar): then the palm normal is +x whether it is taken from the plane
# wrist-index-middle MCP (as in the recording) or from the index-little MCP line (app/human/wrist_frame.py),
# so re-estimating the wrist frame from these keypoints returns them unchanged.
_BASE_RATIOS = np.array([
    [0.05, 0.16, 0.14],  # thumb CMC
    [0.0, 0.14, 0.50],  # index MCP
    [0.0, 0.0, _MIDDLE_MCP_Z],  # middle MCP
    [0.0, -0.11, 0.48],  # ring MCP
    [0.0, -0.19, 0.40],  # little MCP
])  # fmt: skip
# Rest splay at zero abduction (deg, toward +y = thumb side), so that straight fingers fan slightly as relaxed
# hands do (the recording's medians are 13, 0, -8, -23 deg, with some active abduction in them).
_SPLAY_DEG = np.array([45.0, 8.0, 0.0, -8.0, -20.0])
_THUMB_PALMAR_TILT_DEG = 0.0  # thumb metacarpal in the palm plane at q = 0; CMC abduction lifts it out
_THUMB_PRONATION_DEG = 60.0  # flexion plane turned from "toward the palm" to "across the palm"

_DEG = np.pi / 180.0
# Joint ranges (deg): typical normal active ROM as tabulated by Eaton ("Normal range of motion reference
# values", e-hand.com; the AAOS table is within 10 deg): finger MCP 0-90, PIP 0-100, DIP 0-80, thumb MCP
# 10 hyperextension to 55, thumb IP 15 hyperextension to 80, thumb palmar/radial abduction 45/60. Finger PIP
# is widened to 110 (a tight fist) and finger abduction is +-20 (the clinical MCP abduction, ~20 each way).
# The thumb CMC rows are ranges of this model's simplified joints, not of the anatomical saddle axes.
_FINGER_RANGE_DEG = np.array([[-20.0, 20.0], [0.0, 90.0], [0.0, 110.0], [0.0, 80.0]])
_THUMB_RANGE_DEG = np.array([[-20.0, 60.0], [-20.0, 50.0], [-10.0, 55.0], [-15.0, 80.0]])
_LOWER = np.concatenate([_THUMB_RANGE_DEG[:, 0], np.tile(_FINGER_RANGE_DEG[:, 0], 4)]) * _DEG
_UPPER = np.concatenate([_THUMB_RANGE_DEG[:, 1], np.tile(_FINGER_RANGE_DEG[:, 1], 4)]) * _DEG
_MIRROR = np.array([1.0, -1.0, 1.0])  # right → left: negate y


def _is_real(x) -> bool:
    """True for a finite int/float (not bool), so that range checks on it are meaningful."""
    numeric = isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
    return numeric and bool(np.isfinite(x))


@dataclass(frozen=True)
class HandShape:
    """Size and side of a hand; frozen so that it is a safe default argument and can be shared freely.

    hand_length: metres, wrist keypoint to middle fingertip with the fingers straight.
    dip_coupling: q_dip / q_pip used by ``couple`` (2/3 is the common tendon-coupling estimate).
    """

    hand_length: float = 0.18
    side: Literal["right", "left"] = "right"
    dip_coupling: float = 2.0 / 3.0

    def __post_init__(self) -> None:
        if not (_is_real(self.hand_length) and self.hand_length > 0):
            raise InvalidInput(f"hand_length: must be a positive number of metres, got {self.hand_length!r}")
        if self.side not in ("right", "left"):
            raise InvalidInput(f"side: must be 'right' or 'left', got {self.side!r}")
        if not (_is_real(self.dip_coupling) and self.dip_coupling >= 0):
            raise InvalidInput(f"dip_coupling: must be a finite number >= 0, got {self.dip_coupling!r}")


def _rotation(a, i: int, j: int, sign: float) -> np.ndarray:
    """a: (...) rad → (..., 3, 3), a rotation in the (i, j) plane: R[i, i] = R[j, j] = cos a, R[i, j] = sign·sin a.
    Filled in place: the streaming path builds a few of these per frame, and stacking nine arrays costs more
    than the arithmetic."""
    a = np.asarray(a, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((*a.shape, 3, 3))
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i], R[..., j, j] = c, c
    R[..., i, j], R[..., j, i] = sign * s, -sign * s
    return R


def _rot_x(a: np.ndarray) -> np.ndarray:
    """a: (...) rad → (..., 3, 3)."""
    return _rotation(a, 1, 2, -1.0)


def _rot_y(a: np.ndarray) -> np.ndarray:
    """a: (...) rad → (..., 3, 3); rotates +z toward +x, the flexion sense of every joint here."""
    return _rotation(a, 0, 2, 1.0)


def _rot_z(a: np.ndarray) -> np.ndarray:
    """a: (...) rad → (..., 3, 3)."""
    return _rotation(a, 0, 1, -1.0)


def _base_rotations() -> np.ndarray:
    """(5, 3, 3) R_wrist_base, right hand: columns = flexion direction, y = z × x, bone direction at q = 0.

    Abduction is a rotation about −x_base so that positive angles turn the digit toward +y (thumb side).
    """
    R_wrist_base = _rot_x(-_SPLAY_DEG * _DEG)
    tilt, pronation = np.array(_THUMB_PALMAR_TILT_DEG * _DEG), np.array(-_THUMB_PRONATION_DEG * _DEG)
    R_wrist_base[0] = R_wrist_base[0] @ _rot_y(tilt) @ _rot_z(pronation)
    return R_wrist_base


class HumanHandModel:
    """Forward kinematics of a 20-joint hand (4 per digit), batched over any leading dimensions."""

    joint_names = JOINT_NAMES
    n_joints = N_JOINTS

    def __init__(self, shape: HandShape = HandShape()) -> None:
        if not isinstance(shape, HandShape):
            raise InvalidInput(f"shape: expected a HandShape, got {type(shape).__name__}")
        self.shape = shape
        self.segment_lengths = SEGMENT_RATIOS * shape.hand_length  # (5, 3) m, base → tip per digit
        self.p_wrist_bases = _BASE_RATIOS * shape.hand_length  # (5, 3) m, right hand: keypoints 1,5,9,13,17
        self._R_wrist_base = _base_rotations()  # (5, 3, 3), right hand
        self.lower = _LOWER.copy()
        self.upper = _UPPER.copy()
        for a in (self.segment_lengths, self.p_wrist_bases, self.lower, self.upper):
            a.flags.writeable = False

    @property
    def R_wrist_base(self) -> np.ndarray:
        """(5, 3, 3) each digit's base frame in the wrist frame, right hand: columns flexion direction, y,
        bone direction at q = 0 (abduction turns about −x of it)."""
        return self._R_wrist_base

    # -- input boundary ------------------------------------------------------------------------------------
    def _check_q(self, q, name: str = "q") -> np.ndarray:
        """Validate once so the core can assume a finite (..., 20) float64 array."""
        try:
            q = np.asarray(q, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInput(f"{name}: not a numeric array ({exc})") from exc
        if q.ndim == 0 or q.shape[-1] != N_JOINTS:
            raise InvalidInput(
                f"{name}: last dimension must be {N_JOINTS} joint angles (rad, order joint_names), "
                f"got shape {q.shape}"
            )
        if not np.isfinite(q).all():
            n_bad = int((~np.isfinite(q)).sum())
            raise InvalidInput(f"{name}: holds {n_bad} non-finite value(s) (NaN or inf)")
        return q

    # -- joint space ---------------------------------------------------------------------------------------
    def couple(self, q) -> np.ndarray:
        """q: (..., 20) → a copy with each finger DIP = dip_coupling · PIP (thumb untouched).

        Fingers cannot flex the DIP independently of the PIP in normal use (shared FDP tendon), so poses
        built from abduction/MCP/PIP alone look human only after this.
        """
        q = self._check_q(q).copy()
        q[..., _DIP] = self.shape.dip_coupling * q[..., _PIP]
        return q

    def clip(self, q) -> np.ndarray:
        """q: (..., 20) → q clipped to [lower, upper]."""
        return np.clip(self._check_q(q), self.lower, self.upper)

    def rest_pose(self) -> np.ndarray:
        """(20,) a relaxed hand: fingers slightly curled, more so toward the little finger (cascade)."""
        thumb = [0.0, 0.0, 15.0, 5.0]
        fingers = [[0.0, mcp, 30.0, 0.0] for mcp in (15.0, 20.0, 25.0, 30.0)]
        return self.couple(np.concatenate([thumb, *fingers]) * _DEG)

    # -- forward kinematics --------------------------------------------------------------------------------
    def _forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q: (..., 20) valid → p_wrist_kp (..., 21, 3), R_wrist_tip (..., 5, 3, 3), right hand."""
        q = q.reshape(*q.shape[:-1], 5, 4)
        R_wrist_abd = self._R_wrist_base @ _rot_x(-q[..., 0])  # (..., 5, 3, 3)
        theta = np.cumsum(q[..., 1:], axis=-1)  # (..., 5, 3): parallel axes, so flexion angles add
        R_wrist_tip = R_wrist_abd @ _rot_y(theta[..., -1])
        d_abd_seg = np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], axis=-1)  # (..., 5, 3, 3)
        d_wrist_seg = np.einsum("...fij,...fkj->...fki", R_wrist_abd, d_abd_seg)
        p_wrist_joints = self.p_wrist_bases[:, None, :] + np.cumsum(
            self.segment_lengths[..., None] * d_wrist_seg, axis=-2
        )  # (..., 5, 3, 3): the 3 keypoints after each base
        p_wrist_base = np.broadcast_to(self.p_wrist_bases[:, None, :], p_wrist_joints[..., :1, :].shape)
        p_wrist_digit = np.concatenate([p_wrist_base, p_wrist_joints], axis=-2)  # (..., 5, 4, 3)
        batch = q.shape[:-2]
        p_wrist_kp = np.concatenate([np.zeros((*batch, 1, 3)), p_wrist_digit.reshape(*batch, 20, 3)], axis=-2)
        return p_wrist_kp, R_wrist_tip

    def tip_rotations(self, q) -> np.ndarray:
        """q: (..., 20) rad → R_wrist_tip (..., 5, 3, 3), thumb..little: the rotation of ``fingertip_poses``
        without the keypoints (what a keypoint input's fingertip orientations need)."""
        q = self._check_q(q).reshape(*np.shape(q)[:-1], 5, 4)
        R = self._R_wrist_base @ _rot_x(-q[..., 0]) @ _rot_y(q[..., 1:].sum(-1))
        return _MIRROR[:, None] * R * _MIRROR if self.shape.side == "left" else R

    def keypoints(self, q) -> np.ndarray:
        """q: (..., 20) rad → p_wrist_kp (..., 21, 3) metres, MediaPipe order, wrist frame of this side."""
        p_wrist_kp, _ = self._forward(self._check_q(q))
        return p_wrist_kp * _MIRROR if self.shape.side == "left" else p_wrist_kp

    def fingertip_poses(self, q) -> np.ndarray:
        """q: (..., 20) rad → T_wrist_tip (..., 5, 4, 4), thumb..little.

        Tip frame: z along the distal segment (out of the tip), x toward the pad (the flexion side),
        y = z × x; origin at the tip keypoint. For a left hand R is conjugated by the mirror, which keeps it
        a rotation and gives the mirrored tip frame with the same x/z meaning.
        """
        p_wrist_kp, R_wrist_tip = self._forward(self._check_q(q))
        p_wrist_tip = p_wrist_kp[..., TIP_KEYPOINTS, :]
        if self.shape.side == "left":
            p_wrist_tip = p_wrist_tip * _MIRROR
            R_wrist_tip = _MIRROR[:, None] * R_wrist_tip * _MIRROR
        T_wrist_tip = np.zeros((*R_wrist_tip.shape[:-2], 4, 4))
        T_wrist_tip[..., :3, :3] = R_wrist_tip
        T_wrist_tip[..., :3, 3] = p_wrist_tip
        T_wrist_tip[..., 3, 3] = 1.0
        return T_wrist_tip


# -- scripted sequences ------------------------------------------------------------------------------------
POSE_KINDS = ("open_close", "pinch", "wave")


def _open_pose() -> np.ndarray:
    """(20,) a flat open hand, thumb slightly abducted so it clears the index finger."""
    q = np.zeros(N_JOINTS)
    q[0] = 15.0 * _DEG
    return q


def _fist_pose(model: HumanHandModel) -> np.ndarray:
    """(20,) a full fist: MCP 90, PIP 100 deg, thumb folded over the fingers."""
    q = np.concatenate([[10.0, 40.0, 50.0, 60.0], np.tile([0.0, 90.0, 100.0, 0.0], 4)]) * _DEG
    return model.couple(q)


@functools.lru_cache(maxsize=16)
def pinch_pose(dip_coupling: float) -> np.ndarray:
    """(20,) thumb tip exactly on the index tip; there is no closed form, so it is solved numerically.

    The index is held in a nominal pinch (MCP 45, PIP 50 deg) and the thumb IP at 25 deg; the three
    remaining thumb joints then meet three equations (tip on tip), a square system with an isolated root
    that a Newton-type solver hits to machine precision, so the fixtures rebuild bit-for-bit. Angles do not
    depend on hand_length (every length is a ratio of it), so the solve is cached on the coupling alone, and
    it holds for a left hand too (the mirror of a pinch is a pinch).
    """
    model = HumanHandModel(HandShape(hand_length=1.0, dip_coupling=dip_coupling))
    q0 = model.couple(np.concatenate([[20.0, 30.0, 25.0, 25.0], [0.0, 45.0, 50.0, 0.0], np.zeros(12)]) * _DEG)

    def with_thumb(x: np.ndarray) -> np.ndarray:
        q = q0.copy()
        q[:3] = x
        return q

    def gap(x: np.ndarray) -> np.ndarray:
        p_wrist_kp = model.keypoints(with_thumb(x))
        return p_wrist_kp[4] - p_wrist_kp[8]

    sol = root(gap, q0[:3], method="hybr", options={"xtol": 1e-12})
    q = with_thumb(sol.x)
    if np.linalg.norm(gap(sol.x)) > 1e-12 or np.any(q < _LOWER) or np.any(q > _UPPER):  # unit hand: 1e-12 L
        raise RetargetError(
            f"pinch: no thumb pose puts the thumb tip on the index tip within the joint ranges "
            f"(dip_coupling={dip_coupling}; solver: {sol.message})"
        )
    q.flags.writeable = False  # cached: shared by every caller
    return q


def _ease(s: np.ndarray) -> np.ndarray:
    """Phase s (cycles) → 0..1..0 per cycle with zero velocity at both ends (cosine easing)."""
    return 0.5 * (1.0 - np.cos(2.0 * np.pi * s))


def pose_sequence(
    kind: str,
    n_frames: int,
    shape: HandShape = HandShape(),
    seed: int = 0,
    noise: float = 0.0,
) -> np.ndarray:
    """A scripted motion → p_wrist_kp (n_frames, 21, 3) metres, wrist frame of ``shape.side``.

    open_close: open hand → full fist → open. pinch: open → thumb tip on index tip (midway) → open.
    wave: the four fingers flex and extend twice, each a tenth of a cycle behind the previous one.
    noise: std (m) of Gaussian noise added to every keypoint, wrist included, as a detector would; noisy
    keypoints are then no longer exactly in the wrist frame (keypoint 9 leaves the z axis).
    """
    if kind not in POSE_KINDS:
        raise InvalidInput(f"kind: unknown {kind!r}; valid kinds: {', '.join(POSE_KINDS)}")
    if isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer)) or n_frames < 2:
        raise InvalidInput(f"n_frames: must be an integer >= 2, got {n_frames!r}")
    if not (_is_real(noise) and noise >= 0):
        raise InvalidInput(f"noise: must be a finite std in metres >= 0, got {noise!r}")
    model = HumanHandModel(shape)
    t = np.linspace(0.0, 1.0, int(n_frames))  # (T,)
    q_open = _open_pose()
    if kind == "open_close":
        q = q_open + _ease(t)[:, None] * (_fist_pose(model) - q_open)
    elif kind == "pinch":
        q = q_open + _ease(t)[:, None] * (pinch_pose(shape.dip_coupling) - q_open)
    else:
        q_curl = _fist_pose(model)
        q_curl[:4] = q_open[:4]  # the thumb stays put while the fingers wave
        phase = np.zeros(N_JOINTS)
        phase[4:] = np.repeat(0.1 * np.arange(4), 4)  # index leads, little trails
        q = q_open + _ease(2.0 * t[:, None] - phase) * (q_curl - q_open)
    p_wrist_kp = model.keypoints(q)
    if noise > 0:
        p_wrist_kp = p_wrist_kp + np.random.default_rng(seed).normal(0.0, noise, p_wrist_kp.shape)
    return p_wrist_kp
