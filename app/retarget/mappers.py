"""Pick the mapper a robot config names (``mapper:``): the vector optimiser or the five-to-three mapper.

Both answer the same calls (``new_session().retarget``, ``retarget_batch``, ``joint_names``, ``lower``,
``upper``, ``config.hand/filter/urdf/sim``), so the service and the command line take either.
"""

from __future__ import annotations

import os

from app.config import RobotConfig, read_config, validate_config
from app.errors import ConfigError
from app.retarget.five_to_three import FiveToThree, FiveToThreeConfig
from app.retarget.retargeter import Retargeter

Mapper = Retargeter | FiveToThree
MAPPERS = ("vector", "five_to_three")


def load_mapper(name_or_path: str | os.PathLike) -> Mapper:
    """A config name from ``models/`` or a YAML path → the mapper it names (default ``vector``)."""
    path, raw = read_config(name_or_path)  # read once; the mapper's own config model validates it
    kind = raw.get("mapper", "vector")
    if kind == "vector":
        return Retargeter(validate_config(RobotConfig, path, raw))
    if kind == "five_to_three":
        return FiveToThree(validate_config(FiveToThreeConfig, path, raw))
    raise ConfigError(f"{path}: mapper: {kind!r} is not one of {list(MAPPERS)}")
