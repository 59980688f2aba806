"""A CyberGlove-style 18-sensor data glove → the hand model's 20 joint angles: an input source beside vision.

Sensors (``SENSORS``, index → name) follow the CyberGlove 18-sensor layout. Each reads a raw count (0–255 on a
real glove; floats are accepted so that synthetic input round-trips exactly) that calibration turns into an
angle, angle_rad = gain · (raw − offset), already in the hand model's sign convention (positive abduction
toward the thumb or, for a between-finger sensor, the two fingers spreading apart; positive flexion toward the
palm). A sensor that reads the other way round gets a negative gain, so the mapping below has no signs of its
own. Mapping to ``JOINT_NAMES``:

- thumb_rotation → thumb_cmc_abd (the roll sensor read as palmar abduction, which lifts the thumb out of the
  palm); thumb_index_abd → thumb_cmc_flex (the model's thumb flexes across the palm toward the index, so the
  thumb–index gap closing is flexion: the default gain is negative); thumb_mcp, thumb_ip → the same joints.
  The real gap also moves with the index finger's abduction; the model's cmc_flex ignores that.
- <finger>_mcp, <finger>_pip → the same joints; each DIP is the model's ``couple`` of its PIP (no DIP sensors).
- Abduction: the glove measures only the angle between neighbours (middle_index_abd = index_abd − middle_abd,
  ring_middle_abd = middle_abd − ring_abd, little_ring_abd = ring_abd − little_abd), never the absolute
  splay, so the middle finger is the reference: middle_abd = 0 (the glove has nothing to measure it against;
  the model's wrist frame is built on the middle ray) and the others are chained from it, so
  little_abd = −(ring_middle_abd + little_ring_abd) carries both sensors' errors, and the two at their extremes
  together exceed its ±20° range (clipped). Angle 0 means the model's rest splay, not parallel fingers.
- palm_arch, wrist_flexion, wrist_abduction: the hand model has no joint for them (its keypoints live in the
  wrist frame, and its palm is rigid); ``sensor_angles`` still returns them, calibrated, for callers that do.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.hand_model import JOINT_NAMES, N_JOINTS, TIP_KEYPOINTS, HumanHandModel
from handretarget.human.state import HandState
from handretarget.shipped import find_model, model_names, shipped_dir
from handretarget.yaml_file import read_mapping

SENSORS: tuple[str, ...] = (
    "thumb_rotation",  # 0  → thumb_cmc_abd
    "thumb_mcp",  # 1  → thumb_mcp
    "thumb_ip",  # 2  → thumb_ip
    "thumb_index_abd",  # 3  → thumb_cmc_flex
    "index_mcp",  # 4
    "index_pip",  # 5  → index_pip, and index_dip by couple
    "middle_mcp",  # 6
    "middle_pip",  # 7
    "middle_index_abd",  # 8  → index_abd (middle_abd = 0 is the reference)
    "ring_mcp",  # 9
    "ring_pip",  # 10
    "ring_middle_abd",  # 11 → ring_abd = −this
    "little_mcp",  # 12
    "little_pip",  # 13
    "little_ring_abd",  # 14 → little_abd = −(ring_middle_abd + this)
    "palm_arch",  # 15 no model joint
    "wrist_flexion",  # 16 no model joint
    "wrist_abduction",  # 17 no model joint
)
N_SENSORS = len(SENSORS)
UNUSED_SENSORS = ("palm_arch", "wrist_flexion", "wrist_abduction")
# Sensors read one model joint each, no arithmetic besides calibration.
_DIRECT = {
    "thumb_rotation": "thumb_cmc_abd",
    "thumb_index_abd": "thumb_cmc_flex",
    "thumb_mcp": "thumb_mcp",
    "thumb_ip": "thumb_ip",
    **{f"{f}_{j}": f"{f}_{j}" for f in ("index", "middle", "ring", "little") for j in ("mcp", "pip")},
}
_S = {name: i for i, name in enumerate(SENSORS)}
_J = {name: i for i, name in enumerate(JOINT_NAMES)}
_S_DIRECT = np.array([_S[s] for s in _DIRECT])
_J_DIRECT = np.array([_J[j] for j in _DIRECT.values()])
_CLIP_TOL = 1e-9  # rad: raw 0 or 255 lands a rounding error past a range end; that is not a clip worth reporting
# Glove files live in models/gloves/ because every models/*.yaml is taken for a robot config
# (handretarget.config.available_configs); a name is looked up in each model folder's gloves/, as there
# (handretarget.shipped.find_model).
GLOVES_DIR = shipped_dir("models") / "gloves"


def available_calibrations() -> list[str]:
    return model_names("gloves")


class GloveCalibration(BaseModel):
    """Per-sensor linear calibration, order ``SENSORS``: angle_rad = gain · (raw − offset).

    gain: rad per raw count, non-zero (negative where the sensor counts against the model's sign).
    offset: raw counts read at the model's zero angle (the flat open hand; for abduction, the rest splay).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    gain: tuple[float, ...]
    offset: tuple[float, ...]

    @field_validator("gain", "offset")
    @classmethod
    def _check(cls, value: tuple[float, ...], info) -> tuple[float, ...]:
        if len(value) != N_SENSORS:
            raise ValueError(f"expected {N_SENSORS} values (one per sensor, order SENSORS), got {len(value)}")
        bad = [SENSORS[i] for i, v in enumerate(value) if not np.isfinite(v)]
        if bad:
            raise ValueError(f"non-finite value(s) for sensor(s) {bad}")
        if info.field_name == "gain":
            zero = [SENSORS[i] for i, v in enumerate(value) if v == 0]
            if zero:
                raise ValueError(f"zero gain for sensor(s) {zero}: such a sensor would read no angle at all")
        return value

    @classmethod
    def load(cls, name_or_path: str | os.PathLike) -> GloveCalibration:
        """``models/gloves/<name>.yaml`` or a YAML path → the calibration; ConfigError names file and field."""
        path = Path(name_or_path)
        if not path.suffix:
            path = find_model(f"gloves/{name_or_path}.yaml")
        if not path.is_file():
            raise ConfigError(
                f"unknown glove calibration {str(name_or_path)!r}: not a file, and not one of "
                f"{available_calibrations()}"
            )
        stat = path.stat()
        return _load(path.resolve(), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=32)
def _load(path: Path, mtime_ns: int, size: int) -> GloveCalibration:
    """Parsed once per version of a file (reading the YAML costs more than the reading it calibrates): a
    stateless ``POST /v1/hand`` opens a glove per request. The calibration is frozen, so sharing it is safe;
    an edited file has another mtime or size and is read again. A failure is not cached."""
    raw = read_mapping(path, "a mapping with 'gain' and 'offset' at the top level")
    try:
        return GloveCalibration.model_validate(raw)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or '(top level)'}: {e['msg']}" for e in exc.errors())
        raise ConfigError(f"{path}: {problems}") from exc


def _check_array(x, name: str, width: int, what: str) -> np.ndarray:
    """Validate once so the core can assume a finite (width,) or (T, width) float64 array."""
    expected = f"({width},) or (T, {width}) {what}"
    try:
        arr = np.asarray(x)
    except ValueError as exc:  # ragged nested lists
        raise InvalidInput(f"{name}: expected a numeric array of shape {expected} ({exc})") from exc
    if arr.dtype.kind not in "iuf":
        raise InvalidInput(f"{name}: expected a numeric array of shape {expected}, got dtype {arr.dtype}")
    if arr.ndim not in (1, 2) or arr.shape[-1] != width:
        raise InvalidInput(f"{name}: expected shape {expected}, got shape {arr.shape}")
    arr = arr.astype(np.float64)
    if not np.isfinite(arr).all():
        raise InvalidInput(f"{name}: holds {int((~np.isfinite(arr)).sum())} non-finite value(s) (NaN or inf)")
    return arr


class Glove:
    """Raw glove readings → clipped model joint angles → keypoints; batched over one leading dimension."""

    def __init__(self, calibration: GloveCalibration, model: HumanHandModel | None = None) -> None:
        if not isinstance(calibration, GloveCalibration):
            raise InvalidInput(
                f"calibration: expected a GloveCalibration (e.g. GloveCalibration.load('cyberglove_18')), "
                f"got {type(calibration).__name__}"
            )
        model = HumanHandModel() if model is None else model
        if not isinstance(model, HumanHandModel):
            raise InvalidInput(f"model: expected a HumanHandModel, got {type(model).__name__}")
        self.calibration = calibration
        self.model = model
        self._gain = np.array(calibration.gain)
        self._offset = np.array(calibration.offset)

    # -- sensors -------------------------------------------------------------------------------------------
    def sensor_angles(self, raw) -> np.ndarray:
        """raw: (18,) / (T, 18) counts, order SENSORS → (18,) / (T, 18) rad, unclipped, every sensor."""
        return self._gain * (_check_array(raw, "raw", N_SENSORS, "raw counts, order SENSORS") - self._offset)

    def joint_angles(self, raw) -> tuple[np.ndarray, np.ndarray]:
        """raw: (18,) / (T, 18) counts → (q, clipped): q (20,) / (T, 20) rad, order JOINT_NAMES, inside the
        model's ranges; clipped: bool of q's shape, True where a value was clipped (``clipped.sum(-1)`` is how
        many per frame; an excess under 1e-9 rad, float rounding of a calibrated end stop, is clipped but not
        reported). A clipped joint means a glove worn off calibration or a pose the model cannot make."""
        a = self.sensor_angles(raw)
        q = np.zeros((*a.shape[:-1], N_JOINTS))
        q[..., _J_DIRECT] = a[..., _S_DIRECT]
        q[..., _J["index_abd"]] = a[..., _S["middle_index_abd"]]
        q[..., _J["ring_abd"]] = -a[..., _S["ring_middle_abd"]]
        q[..., _J["little_abd"]] = -a[..., _S["ring_middle_abd"]] - a[..., _S["little_ring_abd"]]
        q_in = np.clip(q, self.model.lower, self.model.upper)  # DIPs are 0 here: never clipped at this step
        q_coupled = self.model.couple(q_in)  # from the clipped PIPs
        q_out = np.clip(q_coupled, self.model.lower, self.model.upper)  # a large dip_coupling can leave the range
        return q_out, (np.abs(q_in - q) > _CLIP_TOL) | (np.abs(q_out - q_coupled) > _CLIP_TOL)

    def raw_from_angles(self, q) -> np.ndarray:
        """q: (20,) / (T, 20) rad → raw (18,) / (T, 18) counts, unrounded: the inverse for tests and synthetic
        input. Only what the glove measures survives: DIPs are ignored (``joint_angles`` re-derives them by
        ``couple``), abductions count only relative to the middle finger, and the sensors the model has no joint
        for read their offset (angle 0). No clipping: angles outside the ranges give counts outside 0–255."""
        q = _check_array(q, "q", N_JOINTS, "joint angles (rad), order JOINT_NAMES")
        a = np.zeros((*q.shape[:-1], N_SENSORS))
        a[..., _S_DIRECT] = q[..., _J_DIRECT]
        a[..., _S["middle_index_abd"]] = q[..., _J["index_abd"]] - q[..., _J["middle_abd"]]
        a[..., _S["ring_middle_abd"]] = q[..., _J["middle_abd"]] - q[..., _J["ring_abd"]]
        a[..., _S["little_ring_abd"]] = q[..., _J["ring_abd"]] - q[..., _J["little_abd"]]
        return a / self._gain + self._offset

    # -- keypoints -----------------------------------------------------------------------------------------
    def keypoints(self, raw) -> np.ndarray:
        """raw: (18,) / (T, 18) → p_wrist_kp (21, 3) / (T, 21, 3) metres, MediaPipe order, wrist frame."""
        q, _ = self.joint_angles(raw)
        return self.model.keypoints(q)

    def state(self, raw) -> HandState:
        """raw: (18,) / (T, 18) → the HandState of a glove input: the joint angles and the keypoints they give."""
        q, _ = self.joint_angles(raw)
        single = q.ndim == 1
        q = q[None] if single else q
        return HandState(self.model.shape.side, self.model.keypoints(q), joint_angles=q, single=single)

    def fingertips(self, raw) -> np.ndarray:
        """raw: (18,) / (T, 18) → p_wrist_tips (5, 3) / (T, 5, 3) metres, thumb..little, wrist frame."""
        return self.keypoints(raw)[..., TIP_KEYPOINTS, :]
