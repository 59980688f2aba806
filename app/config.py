"""Typed robot configs: one YAML file in ``models/`` per robot hand.

A config names the URDF, the joint order of ``qpos``, the wrist frame and the target vectors of the
objective; another hand is another config, not new code.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from app.errors import ConfigError, UnknownRobot
from app.objective.params import ObjectiveParams
from app.retarget.filters import FilterParams
from app.sim.params import SimParams
from app.solver.params import SolverParams
from app.yaml_file import read_mapping

MODELS_DIR = Path(os.environ.get("HANDRETARGET_MODELS", Path(__file__).resolve().parents[1] / "models"))
N_KEYPOINTS = 21


class VectorSpec(BaseModel):
    """One target vector: robot ``links[0]→links[1]`` follows human keypoints ``human[0]→human[1]``."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    links: tuple[str, str]
    human: tuple[int, int]
    group: Literal["plain", "s1", "s2"] = "plain"
    weight: float = Field(1.0, gt=0, description="Factor on this vector's distance and angle weights.")

    @model_validator(mode="after")
    def _check(self) -> VectorSpec:
        for i in self.human:
            if not 0 <= i < N_KEYPOINTS:
                raise ValueError(f"vector {self.name!r}: keypoint index {i} is outside 0..{N_KEYPOINTS - 1}")
        if self.links[0] == self.links[1] or self.human[0] == self.human[1]:
            raise ValueError(f"vector {self.name!r}: its two ends must differ")
        return self


class KeepApartSpec(BaseModel):
    """Two robot points (link frames) kept at least ``distance`` apart by w·max(0, distance − ‖p_a − p_b‖)²:
    the objective's stand-in for collision avoidance between fingers."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    links: tuple[str, str]
    distance: float = Field(gt=0, description="Least distance (m) between the two link frames.")
    weight: float = Field(100.0, gt=0, description="w (cost per m² of overlap); 100: 1 cm inside costs "
                          "as much as a 10 cm error on one target vector.")  # fmt: skip

    @model_validator(mode="after")
    def _check(self) -> KeepApartSpec:
        if self.links[0] == self.links[1]:
            raise ValueError(f"keep_apart {list(self.links)}: its two links must differ")
        return self


class RobotConfig(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    mapper: Literal["vector"] = Field("vector", description="The vector-retargeting optimiser (this config).")
    urdf: Path
    hand: Literal["right", "left"]
    wrist_link: str
    joint_names: tuple[str, ...]
    R_robot_human_rpy: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="Roll-pitch-yaw (rad) taking human wrist-frame vectors into the robot's."
    )
    q_rest: tuple[float, ...] | None = Field(
        None, description="Start pose of a cold solve; default: zeros clipped into the limits."
    )
    vectors: tuple[VectorSpec, ...]
    keep_apart: tuple[KeepApartSpec, ...] = ()
    objective: ObjectiveParams = ObjectiveParams()
    solver: SolverParams = SolverParams()
    filter: FilterParams = FilterParams()
    sim: SimParams = SimParams()

    @model_validator(mode="after")
    def _check(self) -> RobotConfig:
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError("joint_names has duplicates")
        if self.q_rest is not None and len(self.q_rest) != len(self.joint_names):
            raise ValueError(f"q_rest has {len(self.q_rest)} values for {len(self.joint_names)} joints")
        names = [v.name for v in self.vectors]
        if len(set(names)) != len(names):
            raise ValueError("vector names must be unique")
        s1 = [v for v in self.vectors if v.group == "s1"]
        if len({v.links[1] for v in s1}) > 1:
            raise ValueError("all s1 vectors must end at the same (thumb) link")
        s1_fingers = {v.links[0] for v in s1}
        for v in self.vectors:
            if v.group == "s2" and not set(v.links) <= s1_fingers:
                raise ValueError(
                    f"s2 vector {v.name!r} joins {v.links}; both must start an s1 vector "
                    f"(s1 fingers: {sorted(s1_fingers)})"
                )
        return self

    def s1_index_of_link(self) -> dict[str, int]:
        """Position in ``vectors`` of the s1 vector that starts at each pinching finger link."""
        return {v.links[0]: i for i, v in enumerate(self.vectors) if v.group == "s1"}


def available_configs() -> list[str]:
    return sorted(p.stem for p in MODELS_DIR.glob("*.yaml"))


def read_config(name_or_path: str | os.PathLike, **overrides) -> tuple[Path, dict]:
    """``models/<name>.yaml`` or a YAML path → (its path, its top-level mapping with ``overrides`` applied and
    ``urdf`` made absolute): the part every mapper's config shares."""
    path = Path(name_or_path)
    if not path.suffix:
        path = MODELS_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        raise UnknownRobot(
            f"unknown robot config {str(name_or_path)!r}: not a file, and not one of {available_configs()}"
        )
    raw = read_mapping(path)
    raw.update(overrides)
    urdf = Path(raw.get("urdf", ""))
    raw["urdf"] = urdf if urdf.is_absolute() else (path.parent / urdf).resolve()
    return path, raw


def validate_config(model: type[BaseModel], path: Path, raw: dict):
    """``model.model_validate(raw)``, a validation error turned into ConfigError naming the file."""
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


def load_config(name_or_path: str | os.PathLike, **overrides) -> RobotConfig:
    """Load ``models/<name>.yaml`` or a YAML path as a vector-retargeting config; ``overrides`` replace
    top-level fields (tests, CLI). ``app.retarget.mappers.load_mapper`` picks the config by its ``mapper``."""
    path, raw = read_config(name_or_path, **overrides)
    return validate_config(RobotConfig, path, raw)
