"""Where the files the package ships are: ``models/``, ``urdf/`` and ``fixtures/`` sit beside ``app/`` in a
source checkout and inside the package in a wheel (``setup.py`` maps them there)."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def shipped_dir(name: str) -> Path:
    """The shipped folder ``name`` (``models``, ``urdf``, ``fixtures``): inside the package when installed from a
    wheel, else the checkout's folder beside the package."""
    inside = PACKAGE_DIR / name
    return inside if inside.is_dir() else PACKAGE_DIR.parent / name
