"""Robot configs: one YAML file in ``models/`` per robot hand and mapper; another hand is another config.

This module reads a config (a name in ``models/`` or a path), resolves ``mirror_of`` and holds the fields
every mapper's config shares (``MapperConfig``). Each mapper's own typed config extends it
(``handretarget.retarget.vector_config``, ``handretarget.retarget.five_to_three``); ``handretarget.retarget.mappers``
picks it by the config's ``mapper:``.

``mirror_of: NAME`` derives a config from another whose hand is this one's mirror image: everything is
inherited, ``hand`` flips side (a base without one counts as right), ``swap_links: [[a, b], ...]`` swaps
those link names wherever the base config names a link (also as ``a@x,y,z``), and every field the derived
file gives replaces the base's.

``extends: NAME`` or ``[NAME, ...]`` takes every field of those configs (in order, later ones winning) except
their ``name``; the file's own fields win over all: a hybrid config is a Cartesian one and a joint one.

``urdf: ${urdf_dir}/NAME/FILE.urdf`` reads a URDF the user brings from the folder ``HANDRETARGET_URDF_DIR``
names (the command line's ``--urdf-dir`` sets it), laid out like dex-urdf's ``robots/hands``: the shipped
configs of hands whose URDFs are not ours to ship point there.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from handretarget.errors import ConfigError, UnknownRobot, UrdfMissing
from handretarget.retarget.filters import FilterParams
from handretarget.retarget.limiter import LimitParams
from handretarget.robot.urdf import check_movable_joints
from handretarget.shipped import find_model, model_names, shipped_dir
from handretarget.sim.params import SimParams
from handretarget.yaml_file import read_mapping

MODELS_DIR = shipped_dir("models")  # the shipped configs; model_dirs() is where a name is looked up
URDF_DIR_VAR = "HANDRETARGET_URDF_DIR"
URDF_DIR_PREFIX = "${urdf_dir}/"
C = TypeVar("C", bound=BaseModel)


class MapperConfig(BaseModel):
    """The fields of every robot config, whatever its mapper."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    mapper: str
    urdf: Path
    hand: Literal["right", "left"] = Field(description="The human hand it follows.")
    joint_names: tuple[str, ...] = Field(description="The order of qpos.")
    held: tuple[str, ...] = Field(
        (), description="Movable joints of the URDF kept at 0 on purpose; every other movable joint must be in "
        "joint_names (checked when the config is loaded).",
    )
    filter: FilterParams = FilterParams()
    limits: LimitParams = LimitParams()
    sim: SimParams = SimParams()

    @field_validator("joint_names", "held", mode="before")
    @classmethod
    def _names_as_text(cls, value):
        """YAML reads unquoted joint names such as 0 … 15 as numbers; a name is its text."""
        if isinstance(value, (list, tuple)):
            return tuple(str(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in value)
        return value


def available_configs() -> list[str]:
    return model_names()


def _config_path(name_or_path: str | os.PathLike, beside: Path | None = None) -> Path:
    path = Path(name_or_path)
    if not path.suffix:
        near = None if beside is None else beside / f"{name_or_path}.yaml"
        path = near if near is not None and near.is_file() else find_model(f"{name_or_path}.yaml")
    elif beside is not None and not path.is_absolute():
        path = beside / path
    if not path.is_file():
        raise UnknownRobot(
            f"unknown robot config {str(name_or_path)!r}: not a file, and not one of {available_configs()}"
        )
    return path


def _swapped(value, swap: dict[str, str]):
    """``value`` with every link name in ``swap`` replaced, in strings, lists and mappings alike."""
    if isinstance(value, str):
        link, at, point = value.partition("@")
        return swap.get(link, link) + at + point
    if isinstance(value, list):
        return [_swapped(v, swap) for v in value]
    if isinstance(value, dict):
        return {k: _swapped(v, swap) for k, v in value.items()}
    return value


def _mirror(path: Path, raw: dict, seen: tuple[Path, ...]) -> dict:
    """Resolve ``mirror_of`` and ``swap_links`` of the config at ``path`` (see the module docstring)."""
    base_name = raw.pop("mirror_of")
    pairs = raw.pop("swap_links", [])
    if not isinstance(pairs, list) or not all(isinstance(p, list) and len(p) == 2 for p in pairs):
        raise ConfigError(f"{path}: swap_links: expected a list of [link_a, link_b] pairs, got {pairs!r}")
    swap = {str(a): str(b) for a, b in pairs} | {str(b): str(a) for a, b in pairs}
    if len(swap) != 2 * len(pairs):
        raise ConfigError(f"{path}: swap_links: a link appears in more than one pair")
    base_path = _config_path(base_name, path.parent)
    if base_path.resolve() in seen:
        raise ConfigError(f"{path}: mirror_of: {base_name!r} leads back to itself")
    _, base = _read(base_path, (*seen, base_path.resolve()))
    fixed = {k: base.pop(k) for k in ("name", "mapper", "urdf") if k in base}
    base = _swapped(base, swap) | fixed
    side = base.get("hand", "right")  # a config may leave out a right hand (the five-to-three default)
    base["hand"] = {"right": "left", "left": "right"}.get(side, side)
    return base | raw


def _extend(path: Path, raw: dict, seen: tuple[Path, ...]) -> dict:
    """Resolve ``extends`` of the config at ``path`` (see the module docstring)."""
    names = raw.pop("extends")
    names = [names] if isinstance(names, str) else names
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"{path}: extends: expected a config name or a list of them, got {names!r}")
    merged: dict = {}
    for name in names:
        base_path = _config_path(name, path.parent)
        if base_path.resolve() in seen:
            raise ConfigError(f"{path}: extends: {name!r} leads back to itself")
        _, base = _read(base_path, (*seen, base_path.resolve()))
        base.pop("name", None)
        merged |= base
    return merged | raw


def urdf_dir_file(path: Path, under: str) -> Path:
    """``${urdf_dir}/UNDER`` of the config at ``path`` → the file; ConfigError naming the file expected and how
    to say where it is, when the folder is not set or the file is not in it."""
    where = os.environ.get(URDF_DIR_VAR, "").strip()
    how = (f"set {URDF_DIR_VAR} (or --urdf-dir) to a folder laid out like dex-urdf's robots/hands, where "
           f"{under} is (docs/configs.md#hands-whose-urdf-you-bring)")  # fmt: skip
    if not where:
        raise UrdfMissing(f"{path}: urdf: this config reads {under!r} from the URDF folder, which is not set: {how}")
    urdf = Path(where).expanduser().resolve() / under
    if not urdf.is_file():
        raise UrdfMissing(f"{path}: urdf: expected {str(urdf)!r} ({URDF_DIR_VAR}={where}), which is not there: {how}")
    return urdf


def _read(path: Path, seen: tuple[Path, ...]) -> tuple[Path, dict]:
    raw = read_mapping(path)
    if "urdf" in raw and not str(raw["urdf"]).startswith(URDF_DIR_PREFIX):  # resolved once the config is whole
        urdf = Path(str(raw["urdf"]))
        raw["urdf"] = urdf if urdf.is_absolute() else (path.parent / urdf).resolve()
    if "extends" in raw:
        if "mirror_of" in raw:
            raise ConfigError(f"{path}: extends and mirror_of: one or the other")
        raw = _extend(path, raw, seen)
    if "mirror_of" in raw:
        raw = _mirror(path, raw, seen)
    elif "swap_links" in raw:
        raise ConfigError(f"{path}: swap_links: only with mirror_of")
    return path, raw


def read_config(name_or_path: str | os.PathLike, **overrides) -> tuple[Path, dict]:
    """``models/<name>.yaml`` or a YAML path → (its path, its top-level mapping with ``mirror_of`` resolved,
    ``urdf`` made absolute and ``overrides`` applied): the part every mapper's config shares."""
    path = _config_path(name_or_path)
    path, raw = _read(path, (path.resolve(),))
    raw.update(overrides)
    raw.setdefault("urdf", path.parent.resolve())
    if str(raw["urdf"]).startswith(URDF_DIR_PREFIX):
        raw["urdf"] = urdf_dir_file(path, str(raw["urdf"])[len(URDF_DIR_PREFIX) :])
    return path, raw


def validate_config(model: type[C], path: Path, raw: dict) -> C:
    """``model.model_validate(raw)``, a validation error turned into ConfigError naming the file."""
    try:
        config = model.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
    if isinstance(config, MapperConfig) and config.urdf.suffix == ".urdf":
        check_movable_joints(config.urdf, config.joint_names, config.held)
    return config


def load_config(model: type[C], name_or_path: str | os.PathLike, **overrides) -> C:
    """Load ``models/<name>.yaml`` or a YAML path as a ``model`` config; ``overrides`` replace top-level fields
    (tests, CLI). ``handretarget.retarget.mappers.load_mapper_config`` picks the model by the config's ``mapper``."""
    path, raw = read_config(name_or_path, **overrides)
    return validate_config(model, path, raw)
