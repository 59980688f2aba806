"""Where the files the package ships are: ``models/``, ``urdf/`` and ``fixtures/`` sit beside ``app/`` in a
source checkout and inside the package in a wheel (``setup.py`` maps them there)."""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
MODELS_VAR = "HANDRETARGET_MODELS"


def shipped_dir(name: str) -> Path:
    """The shipped folder ``name`` (``models``, ``urdf``, ``fixtures``): inside the package when installed from a
    wheel, else the checkout's folder beside the package."""
    inside = PACKAGE_DIR / name
    return inside if inside.is_dir() else PACKAGE_DIR.parent / name


def model_dirs() -> list[Path]:
    """Where a config or glove name is looked up, first match winning: the folders ``HANDRETARGET_MODELS``
    lists (separated by ``os.pathsep``), then the shipped ``models/``, so a user's config can extend a shipped
    one. Read at each lookup: a server or a test that sets the variable later sees it."""
    given = [Path(p).expanduser() for p in os.environ.get(MODELS_VAR, "").split(os.pathsep) if p.strip()]
    return [*given, shipped_dir("models")]


def find_model(relative: str) -> Path:
    """``relative`` (``NAME.yaml``, ``gloves/NAME.yaml``) in the first of ``model_dirs()`` that has it; the
    shipped one's path when none does (the caller says it is unknown)."""
    candidates = [d / relative for d in model_dirs()]
    return next((c for c in candidates if c.is_file()), candidates[-1])


def model_names(folder: str = "") -> list[str]:
    """The ``*.yaml`` names in ``folder`` (``""``: the configs, ``"gloves"``) of every one of ``model_dirs()``."""
    return sorted({p.stem for d in model_dirs() for p in (d / folder).glob("*.yaml")})
