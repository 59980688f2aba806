"""Files in and out of the CLI: keypoints from .npz or .json, joint trajectories to .npz (never pickles).

Every problem with a file becomes ``InvalidInput`` naming the file, so ``main`` reports it in one place.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.human.keypoints import as_keypoints
from handretarget.retarget.base import BatchResult
from handretarget.shipped import PACKAGE_DIR, shipped_dir

# The real recording lives in shared/ beside a checkout (not shipped); the generated sequences always are.
RECORDING = PACKAGE_DIR.parent / ".." / "shared" / "fixtures" / "human_hand_right_wrist_frame.npz"
SYNTHETIC = shipped_dir("fixtures") / "synthetic_sequences.npz"
SYNTHETIC_KEYS = ("open_close", "pinch", "wave")


@dataclass(frozen=True)
class KeypointInput:
    keypoints: np.ndarray  # (T, 21, 3) float64, validated; the frame is ``frame``
    frame: str | None  # the frame the source is known to be in, or None when the caller must say
    description: str  # what was read, for reports


def load_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InvalidInput(f"{path}: not a readable .npz file ({exc})") from exc


def _load_json(path: Path):
    try:
        raw = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InvalidInput(f"{path}: not a readable JSON file ({exc})") from exc
    if isinstance(raw, dict):
        if "keypoints" not in raw:
            raise InvalidInput(f"{path}: the JSON object has no key 'keypoints' (keys: {sorted(raw)})")
        return raw["keypoints"]
    if isinstance(raw, list):
        return raw
    raise InvalidInput(f"{path}: expected a JSON list of keypoints or an object with key 'keypoints'")


def read_keypoints(path: str | Path) -> np.ndarray:
    """.npz with array ``keypoints`` or .json (a list, or ``{"keypoints": ...}``) → (T, 21, 3) float64."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        arrays = load_npz(path)
        if "keypoints" not in arrays:
            raise InvalidInput(f"{path}: no array 'keypoints' (arrays: {sorted(arrays)})")
        raw = arrays["keypoints"]
    elif suffix == ".json":
        raw = _load_json(path)
    else:
        raise InvalidInput(f"{path}: expected a .npz or .json file, got {suffix or 'no suffix'!r}")
    return as_keypoints(raw, f"{path}: keypoints")[0]


def default_input() -> KeypointInput:
    """The real recording (wrist frame) when shared/ is beside the repository, else the generated sequences."""
    if RECORDING.is_file():
        return KeypointInput(read_keypoints(RECORDING), "wrist", f"recording {RECORDING.name}")
    arrays = load_npz(SYNTHETIC)
    p = np.concatenate([arrays[k] for k in SYNTHETIC_KEYS])
    return KeypointInput(as_keypoints(p)[0], "wrist", f"synthetic {SYNTHETIC.name} ({'+'.join(SYNTHETIC_KEYS)})")


@dataclass(frozen=True)
class Readings:
    """An input device's readings from a .jsonl file, in order."""

    device: str
    readings: list[dict]  # each reading's fields, as the device's ``Fields`` take them
    t: list[float | None]  # each reading's time, s, where the line gives one


def read_readings(path: str | Path) -> Readings:
    """.jsonl, one reading per line: ``{"device": KIND, "reading": {...}, "t": s}`` (``t`` optional), one
    device per file: the lines a client would send as ``hand`` messages."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    kinds, readings, times = set(), [], []
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInput(f"{path}: not a readable text file ({exc})") from exc
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InvalidInput(f"{path}:{n}: not valid JSON ({exc})") from exc
        if not (isinstance(obj, dict) and isinstance(obj.get("device"), str) and isinstance(obj.get("reading"), dict)):
            raise InvalidInput(f'{path}:{n}: expected {{"device": KIND, "reading": {{...}}, "t": s}}')
        t = obj.get("t")
        if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float)) or not np.isfinite(t)):
            raise InvalidInput(f"{path}:{n}: t: expected a finite number of seconds, got {t!r}")
        kinds.add(obj["device"])
        readings.append(obj["reading"])
        times.append(None if t is None else float(t))
    if len(kinds) != 1:
        raise InvalidInput(f"{path}: expected the readings of one device, got {sorted(kinds) or 'no readings'}")
    return Readings(kinds.pop(), readings, times)


def write_result(path: str | Path, joint_names: list[str], result: BatchResult) -> Path:
    """qpos (T, N) float64, joint_names, cost (T,), converged (T,) bool, iterations (T,) → ``path`` as given."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:  # a file object, so numpy does not append a second .npz
        np.savez(
            f,
            qpos=np.asarray(result.qpos, dtype=np.float64),
            joint_names=np.array(joint_names, dtype=str),
            cost=np.asarray(result.cost, dtype=np.float64),
            converged=np.asarray(result.converged, dtype=bool),
            iterations=np.asarray(result.iterations, dtype=np.int64),
        )
    return path


def read_trajectory(path: str | Path) -> tuple[np.ndarray, list[str]]:
    """An .npz as ``handretarget retarget`` writes it → (qpos (T, N) float64, joint_names)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInput(f"{path}: no such file")
    data = load_npz(path)
    missing = [k for k in ("qpos", "joint_names") if k not in data]
    if missing:
        raise InvalidInput(f"{path}: missing array(s) {missing} (has {sorted(data)})")
    qpos = np.asarray(data["qpos"], dtype=np.float64)
    names = [str(n) for n in data["joint_names"]]
    if qpos.ndim != 2 or qpos.shape[1] != len(names):
        raise InvalidInput(f"{path}: qpos has shape {qpos.shape} for {len(names)} joint_names")
    return qpos, names


def read_trajectory_for(path: str | Path, config) -> np.ndarray:
    """``read_trajectory``, columns put in ``config.joint_names`` order; InvalidInput if the joints differ."""
    qpos, names = read_trajectory(path)
    if sorted(names) != sorted(config.joint_names):
        raise InvalidInput(f"{path}: joint_names {names} do not match config {config.name!r}")
    return qpos[:, [names.index(j) for j in config.joint_names]]
