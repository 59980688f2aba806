"""URDF text helpers shared by the generators (``make_allegro.py``, ``make_three_finger.py``). Stdlib only,
so the Allegro generator still runs before the project's virtualenv exists; each generator finds this file
beside it (a script's folder is the first entry of ``sys.path``)."""

from __future__ import annotations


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
