"""Pick the mapper a robot config names (``mapper:``, default ``vector``): the one place that knows them all.

A new mapper is one new file with a ``MapperBase`` subclass, and one line in ``MAPPERS``.
"""

from __future__ import annotations

import os
from typing import Protocol

from handretarget.config import MapperConfig, read_config, validate_config
from handretarget.errors import ConfigError
from handretarget.retarget.base import Mapper, MapperBase
from handretarget.retarget.cartesian import CartesianMapper
from handretarget.retarget.five_to_three import FiveToThree
from handretarget.retarget.hybrid import HybridMapper
from handretarget.retarget.joint import JointMapper
from handretarget.retarget.vector import Retargeter


class MapperClass(Protocol):
    """A mapper class as the registry uses it: its kind, its config model, and built from a config alone."""

    KIND: str
    Config: type[MapperConfig]

    def __call__(self, config, /) -> MapperBase: ...


MAPPERS: dict[str, MapperClass] = {
    m.KIND: m for m in (Retargeter, FiveToThree, JointMapper, CartesianMapper, HybridMapper)
}


def _kind(path, raw: dict) -> MapperClass:
    kind = raw.get("mapper", "vector")
    if kind not in MAPPERS:
        raise ConfigError(f"{path}: mapper: {kind!r} is not one of {list(MAPPERS)}")
    return MAPPERS[kind]


def load_mapper_config(name_or_path: str | os.PathLike, **overrides) -> MapperConfig:
    """A config name from ``models/`` or a YAML path → its mapper's typed config."""
    path, raw = read_config(name_or_path, **overrides)
    return validate_config(_kind(path, raw).Config, path, raw)


def mapper_for(config: MapperConfig) -> Mapper:
    """A validated config (``load_mapper_config``'s) → the mapper it names, every other argument at its default."""
    return MAPPERS[config.mapper](config)


def load_mapper(name_or_path: str | os.PathLike) -> Mapper:
    """A config name from ``models/`` or a YAML path → the mapper it names."""
    path, raw = read_config(name_or_path)  # read once; the mapper's own config model validates it
    mapper = _kind(path, raw)
    return mapper(validate_config(mapper.Config, path, raw))
