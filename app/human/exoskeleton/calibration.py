"""Calibrating the exoskeleton to an operator: one arc-fitting sweep per tracked finger → each finger's base
frame ^W T_B in the device frame {W} and its phalanges.

Base frame (the convention of ``handretarget.human.exoskeleton.finger``): origin the fitted base P; y_B the arc plane's
normal (the flexion axis), signed so that the sweep is a positive turn about it, i.e. flexion (the sweep must
flex the finger; one whose tip rose toward the device's +z, the back of the hand it is worn on, is warned
about); x_B the
finger's straight direction at the start of the sweep (the first sample, projected into the plane), so
θ2 = 0 is the pose the sweep began in and θ1 = 0 the sweep's plane; z_B = x_B × y_B.

Phalanges: d_j = L · d̂_j / (d̂1 + d̂2 + d̂3), with d̂ the nominal proportions of the parametric hand
(``handretarget.human.hand_model.SEGMENT_RATIOS``: Buryanov & Kotiuk 2010, docs/exoskeleton.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.arc_fit import ArcFit, Plane, check_points, fit_points
from handretarget.human.exoskeleton.finger import COUPLING, FingerLengths
from handretarget.human.hand_model import FINGERS, SEGMENT_RATIOS

TRACKED = ("thumb", "index", "middle")
MIN_SPAN_DEG = 30.0  # a shorter arc leaves its centre poorly determined along the chord's normal
MAX_RESIDUAL_M = 0.002  # a sweep that fits worse was not a straight finger about a fixed base
MAX_BASE_STD_M = 0.002  # the fit's own σ of the base (1σ): beyond it the sweep did not fix where the base is
LENGTH_RANGE_M = (0.04, 0.2)  # a fitted finger outside it is not a finger
MAX_KKT_CONDITION = 1e12


@dataclass(frozen=True)
class FingerCalibration:
    digit: str
    T_W_B: np.ndarray  # (4, 4) the finger's base frame in the device frame {W}
    lengths: FingerLengths
    fit: ArcFit | None  # None: a base frame and lengths given by hand (measured), not fitted
    warnings: tuple[str, ...] = ()

    def to_json(self) -> dict:
        f = self.fit
        out = {
            "base_position_m": self.T_W_B[:3, 3].tolist(),
            "length_m": self.lengths.total,
            "phalanges_m": [self.lengths.d1, self.lengths.d2, self.lengths.d3],
            "coupling": self.lengths.kappa,
            "T_W_B": self.T_W_B.tolist(),
            "warnings": list(self.warnings),
        }
        if f is None:
            return out | {"fit": None}
        return out | {
            "fit": {
                "plane_normal": f.plane.normal.tolist(),
                "plane_offset_m": f.plane.offset,
                "plane_condition": _json_number(f.plane.condition),
                "residual_rms_m": f.residual_rms,
                "out_of_plane_rms_m": f.out_of_plane_rms,
                "span_deg": f.span_deg,
                "plane_method": f.plane.method,
                "kkt_condition": _json_number(f.kkt_condition),
                "base_std_m": _json_number(f.base_std_m),
                "sweep_sign": f.sweep_sign,
            },
        }


def _json_number(x: float) -> float | None:
    """JSON has no infinity: an unbounded condition or σ is written as null (read back as inf)."""
    return float(x) if np.isfinite(x) else None


def _number(x) -> float:
    return np.inf if x is None else float(x)


def nominal_lengths(digit: str, total: float) -> FingerLengths:
    """``total`` (m) split by the nominal phalanx proportions of ``digit``."""
    ratios = SEGMENT_RATIOS[FINGERS.index(digit)]
    d1, d2, d3 = total * ratios / ratios.sum()
    return FingerLengths(float(d1), float(d2), float(d3), COUPLING[digit])


def base_frame(fit: ArcFit, p_W_tips: np.ndarray) -> np.ndarray:
    """^W T_B (4, 4) from the fit and the sweep's tip positions (N, 3), in time order; see the docstring."""
    n = fit.plane.normal
    v0 = p_W_tips[0] - fit.p_W_base
    x = v0 - (v0 @ n) * n
    x = x / np.linalg.norm(x)
    y = fit.sweep_sign * n  # flexion is the positive turn about y_B (it takes x_B toward −z_B)
    z = np.cross(x, y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = fit.p_W_base
    return T


def calibrate_finger(digit: str, points) -> FingerCalibration:
    """One sweep (N, 3) positions or (N, 4, 4) poses in {W}, time order → the finger's calibration."""
    if digit not in FINGERS:
        raise InvalidInput(f"digit: {digit!r} is not one of {list(FINGERS)}")
    p = check_points(points, digit)
    fit = fit_points(p)
    warnings = []
    if fit.span_deg < MIN_SPAN_DEG:
        warnings.append(f"{digit}: the arc spans {fit.span_deg:.0f}°, under {MIN_SPAN_DEG:.0f}°: sweep further")
    if fit.residual_rms > MAX_RESIDUAL_M:
        warnings.append(
            f"{digit}: residual RMS {fit.residual_rms * 1e3:.1f} mm over {MAX_RESIDUAL_M * 1e3:.0f} mm: keep the "
            "finger straight and the hand still"
        )
    if fit.kkt_condition > MAX_KKT_CONDITION:
        warnings.append(f"{digit}: the sphere fit is ill-conditioned (condition {fit.kkt_condition:.1e})")
    if fit.base_std_m > MAX_BASE_STD_M:
        warnings.append(
            f"{digit}: the sweep fixes the base only to ±{fit.base_std_m * 1e3:.0f} mm (over "
            f"{MAX_BASE_STD_M * 1e3:.0f} mm): sweep further, more steadily"
        )
    if not LENGTH_RANGE_M[0] <= fit.length <= LENGTH_RANGE_M[1]:
        warnings.append(f"{digit}: a fitted length of {fit.length * 1e3:.0f} mm is no finger's: repeat the sweep")
    T = base_frame(fit, p)
    far = np.argmax(np.linalg.norm(p - p[0], axis=1))
    if p[far, 2] > p[0, 2]:  # {W}'s z is the back of the hand: a flexing tip goes down, this one rose
        warnings.append(f"{digit}: the sweep moved the tip toward the back of the hand; it must flex the finger")
    return FingerCalibration(digit, T, nominal_lengths(digit, fit.length), fit, tuple(warnings))


@dataclass(frozen=True)
class Calibration:
    """One operator's calibration of the tracked fingers."""

    fingers: dict[str, FingerCalibration]
    operator: str = ""

    def to_json(self) -> dict:
        return {"operator": self.operator, "fingers": {d: f.to_json() for d, f in self.fingers.items()}}

    @classmethod
    def from_json(cls, data) -> Calibration:
        """The JSON ``to_json`` writes (or one written by hand, ``fit: null``) → a calibration; InvalidInput
        naming what is wrong: a tracked finger missing, a phalanx not a positive length, a base frame that is
        not a rigid transform."""
        try:
            fingers_json = data["fingers"]
            missing = [d for d in TRACKED if d not in fingers_json]
            if missing:
                raise ValueError(f"fingers {missing} missing")
            fingers = {d: _finger_from_json(d, fingers_json[d]) for d in TRACKED}
            return cls(fingers, str(data.get("operator", "")))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise InvalidInput(f"calibration: not a calibration as handretarget writes it ({exc})") from None


def _finger_from_json(digit: str, f: dict) -> FingerCalibration:
    fit_json, fit = f["fit"], None
    if fit_json is not None:
        plane = Plane(
            np.asarray(fit_json["plane_normal"], dtype=np.float64), float(fit_json["plane_offset_m"]),
            str(fit_json["plane_method"]), _number(fit_json["plane_condition"]),
        )  # fmt: skip
        fit = ArcFit(
            p_W_base=np.asarray(f["base_position_m"], dtype=np.float64),
            length=float(f["length_m"]),
            plane=plane,
            residual_rms=float(fit_json["residual_rms_m"]),
            out_of_plane_rms=float(fit_json["out_of_plane_rms_m"]),
            span_deg=float(fit_json["span_deg"]),
            kkt_condition=_number(fit_json["kkt_condition"]),
            base_std_m=_number(fit_json["base_std_m"]),
            sweep_sign=float(fit_json["sweep_sign"]),
        )
    d1, d2, d3 = (float(x) for x in f["phalanges_m"])
    kappa = float(f["coupling"])
    if not all(np.isfinite(x) and 0 < x < 1 for x in (d1, d2, d3)) or not (np.isfinite(kappa) and kappa >= 0):
        raise ValueError(f"{digit}: phalanges must be positive lengths under 1 m and the coupling ≥ 0")
    T = np.asarray(f["T_W_B"], dtype=np.float64)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise ValueError(f"{digit}: T_W_B must be a finite 4×4 matrix")
    R = T[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0 or np.abs(T[3] - [0, 0, 0, 1]).max() > 0:
        raise ValueError(f"{digit}: T_W_B must be a rigid transform (orthonormal rotation, bottom row 0 0 0 1)")
    return FingerCalibration(digit, T, FingerLengths(d1, d2, d3, kappa), fit, tuple(f.get("warnings", ())))


def arcs_of(T_W_EE: np.ndarray) -> dict[str, np.ndarray]:
    """Recorded exoskeleton frames (N, 3, 4, 4), in time order → each tracked finger's tip positions (N, 3), as
    ``calibrate`` takes them: a calibration motion recorded through a stream."""
    return {d: T_W_EE[:, k, :3, 3] for k, d in enumerate(TRACKED)}


def calibrate(arcs: dict, operator: str = "") -> Calibration:
    """{digit: sweep} for the tracked fingers (thumb, index, middle) → the operator's calibration."""
    missing = [d for d in TRACKED if d not in arcs]
    if missing:
        raise InvalidInput(f"arcs: missing {missing}; give one sweep for each of {list(TRACKED)}")
    unknown = sorted(set(arcs) - set(TRACKED))
    if unknown:
        raise InvalidInput(f"arcs: {unknown} are not tracked fingers; expected {list(TRACKED)}")
    return Calibration({d: calibrate_finger(d, arcs[d]) for d in TRACKED}, operator)
