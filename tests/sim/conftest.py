"""Small URDFs written into a test's folder: boxes, meshes made with trimesh, joints between links."""

from __future__ import annotations

from pathlib import Path

import pytest

INERTIAL = (
    '<inertial><mass value="{mass}"/>'
    '<inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>'
)


class UrdfWriter:
    """Pieces of URDF text, and ``write`` to put them together in ``folder``."""

    def __init__(self, folder: Path):
        self.folder = folder

    @staticmethod
    def box(size=(0.04, 0.04, 0.04), xyz=(0.0, 0.0, 0.0)) -> str:
        return f'<origin xyz="{" ".join(map(str, xyz))}"/><geometry><box size="{" ".join(map(str, size))}"/></geometry>'

    @staticmethod
    def mesh(filename: str, scale: str | None = None) -> str:
        scaled = f' scale="{scale}"' if scale else ""
        return f'<geometry><mesh filename="{filename}"{scaled}/></geometry>'

    @staticmethod
    def link(name: str, visual: str | None = None, collision: str | None = None, mass: float | None = 0.05) -> str:
        parts = [INERTIAL.format(mass=mass) if mass is not None else ""]
        parts += [f"<visual>{visual}</visual>"] if visual else []
        parts += [f"<collision>{collision}</collision>"] if collision else []
        return f'<link name="{name}">{"".join(parts)}</link>'

    @staticmethod
    def joint(name: str, parent: str, child: str, kind: str = "revolute", xyz=(0.0, 0.0, 0.0), axis=(0, 0, 1)) -> str:
        movable = kind != "fixed"
        return (
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}"/>'
            + (f'<axis xyz="{" ".join(map(str, axis))}"/><limit lower="-1.5" upper="1.5" effort="5" velocity="10"/>'
               if movable else "")  # fmt: skip
            + "</joint>"
        )

    def write(self, *parts: str, name: str = "hand.urdf") -> Path:
        path = self.folder / name
        path.write_text(f'<?xml version="1.0"?>\n<robot name="test_hand">{"".join(parts)}</robot>\n', encoding="utf-8")
        return path

    def box_mesh(self, name: str, extents=(0.02, 0.03, 0.04)) -> Path:
        """A box mesh file of ``extents`` (m), its format by ``name``'s extension (trimesh writes it)."""
        import trimesh

        path = self.folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        trimesh.creation.box(extents).export(path)
        return path


@pytest.fixture
def urdf_writer(tmp_path) -> UrdfWriter:
    return UrdfWriter(tmp_path)
