"""Calibrating the exoskeleton to an operator: one arc-fitting sweep per tracked finger → each finger's base
frame ^W T_B in the device frame {W} and its phalanges.

Base frame (the convention of ``app.human.exoskeleton.finger``): origin the fitted base P; y_B the arc plane's
normal (the flexion axis), signed so that the sweep flexes the finger (moves the tip toward −z_B); x_B the
finger's straight direction at the start of the sweep (the first sample, projected into the plane), so
θ2 = 0 is the pose the sweep began in and θ1 = 0 the sweep's plane; z_B = x_B × y_B.

Phalanges: d_j = L · d̂_j / (d̂1 + d̂2 + d̂3), with d̂ the nominal proportions of the parametric hand
(``app.human.hand_model.SEGMENT_RATIOS``: Buryanov & Kotiuk 2010, docs/exoskeleton.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.errors import InvalidInput
from app.human.exoskeleton.arc_fit import ArcFit, Plane, fit_arc
from app.human.exoskeleton.finger import COUPLING, FingerLengths
from app.human.hand_model import FINGERS, SEGMENT_RATIOS

TRACKED = ("thumb", "index", "middle")
MIN_SPAN_DEG = 30.0  # a shorter arc leaves its centre poorly determined along the chord's normal
MAX_RESIDUAL_M = 0.002  # a sweep that fits worse was not a straight finger about a fixed base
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
                "plane_condition": f.plane.condition,
                "residual_rms_m": f.residual_rms,
                "out_of_plane_rms_m": f.out_of_plane_rms,
                "span_deg": f.span_deg,
                "plane_method": f.plane.method,
                "kkt_condition": f.kkt_condition,
            },
        }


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
    y = n
    z = np.cross(x, y)
    if ((p_W_tips - fit.p_W_base) @ z).mean() > 0:  # the sweep went toward +z: flexion is about −n
        y, z = -y, -z
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = fit.p_W_base
    return T


def calibrate_finger(digit: str, points) -> FingerCalibration:
    """One sweep (N, 3) positions or (N, 4, 4) poses in {W}, time order → the finger's calibration."""
    if digit not in FINGERS:
        raise InvalidInput(f"digit: {digit!r} is not one of {list(FINGERS)}")
    fit = fit_arc(points, digit)
    p = np.asarray(points, dtype=np.float64)
    p = p[:, :3, 3] if p.ndim == 3 else p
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
    return FingerCalibration(digit, base_frame(fit, p), nominal_lengths(digit, fit.length), fit, tuple(warnings))


@dataclass(frozen=True)
class Calibration:
    """One operator's calibration of the tracked fingers."""

    fingers: dict[str, FingerCalibration]
    operator: str = ""

    def to_json(self) -> dict:
        return {"operator": self.operator, "fingers": {d: f.to_json() for d, f in self.fingers.items()}}

    @classmethod
    def from_json(cls, data: dict) -> Calibration:
        """The JSON ``to_json`` writes → a calibration (the fit's figures kept as reported)."""
        try:
            fingers = {}
            for digit, f in data["fingers"].items():
                fit_json, fit = f["fit"], None
                if fit_json is not None:
                    plane = Plane(
                        np.asarray(fit_json["plane_normal"], dtype=np.float64), float(fit_json["plane_offset_m"]),
                        str(fit_json["plane_method"]), float(fit_json["plane_condition"]),
                    )
                    fit = ArcFit(
                        p_W_base=np.asarray(f["base_position_m"], dtype=np.float64),
                        length=float(f["length_m"]),
                        plane=plane,
                        residual_rms=float(fit_json["residual_rms_m"]),
                        out_of_plane_rms=float(fit_json["out_of_plane_rms_m"]),
                        span_deg=float(fit_json["span_deg"]),
                        kkt_condition=float(fit_json["kkt_condition"]),
                    )
                d1, d2, d3 = (float(x) for x in f["phalanges_m"])
                T = np.asarray(f["T_W_B"], dtype=np.float64)
                if T.shape != (4, 4) or not np.isfinite(T).all():
                    raise ValueError(f"{digit}: T_W_B must be a finite 4×4 matrix")
                lengths = FingerLengths(d1, d2, d3, float(f["coupling"]))
                fingers[digit] = FingerCalibration(digit, T, lengths, fit, tuple(f.get("warnings", ())))
            return cls(fingers, str(data.get("operator", "")))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidInput(f"calibration: not a calibration as handretarget writes it ({exc})") from None


def calibrate(arcs: dict, operator: str = "") -> Calibration:
    """{digit: sweep} for the tracked fingers (thumb, index, middle) → the operator's calibration."""
    missing = [d for d in TRACKED if d not in arcs]
    if missing:
        raise InvalidInput(f"arcs: missing {missing}; give one sweep for each of {list(TRACKED)}")
    unknown = sorted(set(arcs) - set(TRACKED))
    if unknown:
        raise InvalidInput(f"arcs: {unknown} are not tracked fingers; expected {list(TRACKED)}")
    return Calibration({d: calibrate_finger(d, arcs[d]) for d in TRACKED}, operator)
