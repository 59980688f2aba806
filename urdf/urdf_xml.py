"""URDF text helpers shared by the generators (``make_allegro.py``, ``make_leap.py``, ``make_three_finger.py``).
Stdlib only, so the Allegro generator still runs before the project's virtualenv exists; each generator finds this file
beside it (a script's folder is the first entry of ``sys.path``)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path


def number(x: float) -> str:
    """Shortest text that reads back as the same float; integral values without '.0', no '-0'."""
    x = float(x)
    if x == 0.0:
        return "0"
    if x.is_integer():
        return str(int(x))
    return repr(x)


def vector(v) -> str:
    return " ".join(number(c) for c in v)


def origin(xyz, rpy=(0.0, 0.0, 0.0)) -> str:
    return f'<origin xyz="{vector(xyz)}" rpy="{vector(rpy)}"/>'


def shape_lines(tag: str, origin: str, geometry: str, material: str | None) -> list[str]:
    """A ``<visual>`` or ``<collision>`` element, one line per list item."""
    lines = [f"<{tag}>", f"  {origin}", f"  <geometry>{geometry}</geometry>"]
    if material is not None:
        lines.append(f'  <material name="{material}"/>')
    lines.append(f"</{tag}>")
    return lines


def link_lines(name: str, body: list[str]) -> list[str]:
    if not body:
        return [f'<link name="{name}"/>']
    return [f'<link name="{name}">', *(f"  {line}" for line in body), "</link>"]


def write_documents(out_dir: Path, documents: dict[str, str]) -> list[Path]:
    """Write {file name: URDF text} into out_dir (made if absent), LF line ends; return the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for filename, text in documents.items():
        path = out_dir / filename
        path.write_text(text, encoding="utf-8", newline="\n")
        paths.append(path)
    return paths


def generator_main(doc: str, script: str, documents: Callable[[], dict[str, str]], argv: list[str] | None) -> int:
    """A generator's command line: ``--out-dir DIR`` (default the script's folder), then write its documents."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path(script).resolve().parent,
                        help="folder to write the URDFs into (default: this script's folder)")  # fmt: skip
    write_documents(parser.parse_args(argv).out_dir, documents())
    return 0
