"""The vector mapper's config (``mapper: vector``, the default): target vectors and keep-apart pairs.

A person writes human ends by name (``[wrist, thumb_tip]``) and keep-apart pairs as point groups and group
pairs; the loader expands both into what the objective takes (indices; one row per pair of points).
"""

from __future__ import annotations

import math
from itertools import product
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from handretarget.config import MapperConfig
from handretarget.human.keypoints import FINGERTIPS, WRIST, keypoint_index
from handretarget.objective.params import ObjectiveParams
from handretarget.retarget.filters import FilterParams
from handretarget.solver.params import SolverParams

KEEP_APART_WEIGHT = 100.0  # w: 1 cm inside the distance costs as much as a 10 cm error on one target vector
# The output filter of a vector config that names none, chosen with the objective's default weights (see
# app/objective/params.py); a config's `filter:` changes only the fields it gives (`{kind: none}`: no filter).
VECTOR_FILTER = FilterParams(kind="one_euro", min_cutoff=0.3, beta=0.35)


class VectorSpec(BaseModel):
    """One target vector: robot ``links[0]→links[1]`` follows human keypoints ``human[0]→human[1]`` (names
    such as ``thumb_tip``, or indices 0–20)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    links: tuple[str, str]
    human: tuple[int, int]
    group: Literal["plain", "s1", "s2"] = "plain"
    weight: float = Field(1.0, gt=0, description="Factor on this vector's distance and angle weights.")

    @field_validator("human", mode="before")
    @classmethod
    def _names(cls, value):
        if isinstance(value, (list, tuple)):
            return tuple(keypoint_index(v) for v in value)
        return value

    @property
    def wrist_to_fingertip(self) -> bool:
        """Its human side runs from the wrist to a fingertip (``objective.tip_weight``; the quality's wrist→tip)."""
        return self.human[0] == WRIST and self.human[1] in FINGERTIPS

    @model_validator(mode="after")
    def _check(self) -> VectorSpec:
        if self.links[0] == self.links[1] or self.human[0] == self.human[1]:
            raise ValueError(f"vector {self.name!r}: its two ends must differ")
        return self


class KeepApartSpec(BaseModel):
    """Two robot points (link frames, or ``link@x,y,z`` points in a link's frame) kept at least ``distance``
    apart by w·max(0, distance − ‖p_a − p_b‖)²: the objective's stand-in for collisions between fingers."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    links: tuple[str, str]
    distance: float = Field(gt=0, description="Least distance (m) between the two points.")
    weight: float = Field(KEEP_APART_WEIGHT, gt=0, description="w, cost per m² of overlap.")

    @model_validator(mode="after")
    def _check(self) -> KeepApartSpec:
        if self.links[0] == self.links[1]:
            raise ValueError(f"keep_apart {list(self.links)}: its two links must differ")
        return self


class KeepApartGroups(BaseModel):
    """Keep-apart pairs as a person writes them: every point of one group against every point of the other,
    for each pair of groups, less the ``skip`` pairs (in either order)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    distance: float = Field(gt=0, description="Least distance (m) between the points of every pair.")
    weight: float = Field(KEEP_APART_WEIGHT, gt=0, description="w, cost per m² of overlap.")
    points: dict[str, tuple[str, ...]] = Field(description="Group name → its points, e.g. thumb: [link_15.0, ...].")
    pairs: tuple[tuple[str, str], ...] = Field(description="Pairs of group names.")
    skip: tuple[tuple[str, str], ...] = ()

    @model_validator(mode="after")
    def _check(self) -> KeepApartGroups:
        for pair in self.pairs:
            unknown = [g for g in pair if g not in self.points]
            if unknown:
                raise ValueError(f"keep_apart pairs: {unknown} not among the point groups {sorted(self.points)}")
        known = {p for points in self.points.values() for p in points}
        for pair in self.skip:
            if not set(pair) <= known:
                raise ValueError(f"keep_apart skip {list(pair)}: {sorted(set(pair) - known)} is in no point group")
        return self

    def expand(self) -> tuple[KeepApartSpec, ...]:
        skip = {frozenset(p) for p in self.skip}
        return tuple(
            KeepApartSpec(links=(a, b), distance=self.distance, weight=self.weight)
            for g, h in self.pairs
            for a, b in product(self.points[g], self.points[h])
            if frozenset((a, b)) not in skip
        )


class VectorConfig(MapperConfig):
    """A ``mapper: vector`` robot config (``models/allegro_right.yaml``)."""

    mapper: Literal["vector"] = Field("vector", description="The vector-retargeting optimiser (this config).")
    wrist_link: str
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
    filter: FilterParams = VECTOR_FILTER

    @field_validator("filter", mode="before")
    @classmethod
    def _over_vector_filter(cls, value):
        """A mapping changes the vector mapper's filter where it says; a FilterParams is taken whole."""
        if isinstance(value, dict):
            return VECTOR_FILTER.model_dump() | value
        return value

    @field_validator("keep_apart", mode="before")
    @classmethod
    def _expand(cls, value, info: ValidationInfo):
        """The group form (a mapping) → the pairs it stands for; the list form as it is. Either way without the
        pairs of links that ``sim.ignore_collisions`` says are always in contact (a point ``link@x,y,z`` counts
        as its link)."""
        sim = info.data.get("sim")
        touching = {frozenset(p) for p in sim.ignore_collisions} if sim is not None else set()
        if isinstance(value, dict):
            value = KeepApartGroups.model_validate(value).expand()
        if not touching or not isinstance(value, (list, tuple)):
            return value
        specs = [KeepApartSpec.model_validate(s) if isinstance(s, dict) else s for s in value]
        return tuple(s for s in specs if frozenset(x.partition("@")[0] for x in s.links) not in touching)

    @model_validator(mode="after")
    def _check(self) -> VectorConfig:
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError("joint_names has duplicates")
        if self.q_rest is not None and len(self.q_rest) != len(self.joint_names):
            raise ValueError(f"q_rest has {len(self.q_rest)} values for {len(self.joint_names)} joints")
        for field_name in ("R_robot_human_rpy", "q_rest"):
            values = getattr(self, field_name) or ()
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"{field_name}: {list(values)} holds a value that is not a finite number")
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
