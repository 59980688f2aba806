"""Reading a YAML config file whose top level must be a mapping; every failure a ConfigError naming the file."""

from __future__ import annotations

from pathlib import Path

import yaml

from handretarget.errors import ConfigError


def read_mapping(path: Path, expected: str = "a mapping at the top level") -> dict:
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected {expected}")
    return raw
