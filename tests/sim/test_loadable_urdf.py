"""The URDF as PyBullet loads it: meshes in formats PyBullet refuses converted, unreadable ones dropped with one
warning, held joints fixed, all of it cached outside the user's folder."""

from __future__ import annotations

import logging
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import trimesh

from handretarget.errors import ConfigError
from handretarget.robot.urdf import read_urdf
from handretarget.sim.hand import SimHand
from handretarget.sim.loadable_urdf import cache_dir, loadable_urdf


@pytest.fixture
def glb_hand(urdf_writer):
    """A palm with a .glb visual (drawn twice as large) and an .stl collision, and a finger with a .glb visual
    and a box collision, on a revolute joint."""
    w = urdf_writer
    w.box_mesh("meshes/palm.glb")
    w.box_mesh("meshes/palm.stl")
    w.box_mesh("meshes/finger.glb", extents=(0.01, 0.01, 0.05))
    return w.write(
        w.link("palm", visual=w.mesh("meshes/palm.glb", scale="2 2 2"), collision=w.mesh("meshes/palm.stl")),
        w.link("finger", visual=w.mesh("meshes/finger.glb"), collision=w.box((0.01, 0.01, 0.05))),
        w.joint("knuckle", "palm", "finger", xyz=(0.0, 0.0, 0.06)),
    )


def test_a_glb_visual_and_an_stl_collision_load_with_the_urdfs_links(glb_hand, tmp_path):
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    with SimHand(glb_hand, ["knuckle"]) as hand:
        assert sorted(hand.link_names.values()) == sorted(read_urdf(glb_hand)[1]) == ["finger", "palm"]
        visuals = {v[1]: v for v in pb.getVisualShapeData(hand.body, physicsClientId=hand.client)}
        palm_file = visuals[-1][4].decode()
        assert visuals[-1][2] == pb.GEOM_MESH and visuals[-1][3] == (2.0, 2.0, 2.0)  # the scale kept
        lo, hi = pb.getAABB(hand.body, -1, physicsClientId=hand.client)
    assert palm_file.endswith(".obj") and palm_file.startswith(str(cache_dir()))
    assert np.allclose(trimesh.load(palm_file, force="mesh").extents, [0.02, 0.03, 0.04])
    # the collision .stl as it is: PyBullet's box of it is the 2 × 3 × 4 cm box and its collision margin
    assert np.allclose(np.subtract(hi, lo), [0.02, 0.03, 0.04], atol=0.005)
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing written beside it


def test_a_mesh_that_cannot_be_read_is_dropped_with_one_warning(urdf_writer, caplog):
    w = urdf_writer
    (w.folder / "broken.glb").write_bytes(b"not a mesh")
    path = w.write(
        w.link("palm", visual=w.mesh("broken.glb"), collision=w.box()),
        w.link("finger", visual=w.box((0.01, 0.01, 0.05)), collision=w.mesh("broken.glb")),
        w.joint("knuckle", "palm", "finger", xyz=(0.0, 0.0, 0.06)),
    )
    with caplog.at_level(logging.WARNING):
        for _ in range(2):  # the check loads the hand twice: still one warning
            with SimHand(path, ["knuckle"]) as hand:
                visuals = pb.getVisualShapeData(hand.body, physicsClientId=hand.client)
                finger_shapes = pb.getCollisionShapeData(hand.body, 0, physicsClientId=hand.client)
    told = [r.getMessage() for r in caplog.records if "broken.glb" in r.getMessage()]
    assert len(told) == 1, told
    assert "trimesh cannot read it" in told[0] and "dropped: link 'palm''s visual, link 'finger''s collision" in told[0]
    # the palm is drawn from its collision box; the finger has no collision shape left
    assert sorted((v[1], v[2]) for v in visuals) == [(-1, pb.GEOM_BOX), (0, pb.GEOM_BOX)]
    assert finger_shapes == ()


def test_held_joints_become_fixed_where_they_stand_at_zero(glb_hand):
    copy = ET.parse(loadable_urdf(glb_hand, held=["knuckle"]).path).getroot()
    (joint,) = copy.findall("joint")
    assert joint.attrib["type"] == "fixed" and joint.find("limit") is None and joint.find("axis") is None
    assert joint.find("origin").attrib["xyz"] == "0.0 0.0 0.06" and joint.find("child").attrib["link"] == "finger"
    with pytest.raises(ConfigError, match=r"held: \['wrist'\] are not joints of .*; its joints: \['knuckle'\]"):
        loadable_urdf(glb_hand, held=["wrist"])


def test_a_second_load_converts_nothing(glb_hand, monkeypatch):
    calls = []
    real_load = trimesh.load
    monkeypatch.setattr(trimesh, "load", lambda *a, **k: calls.append(a[0]) or real_load(*a, **k))
    first = loadable_urdf(glb_hand)
    assert sorted(os.path.basename(c) for c in calls) == ["finger.glb", "palm.glb"]  # PyBullet reads the .stl
    calls.clear()
    assert loadable_urdf(glb_hand) == first and calls == []
    held = loadable_urdf(glb_hand, held=["knuckle"])  # another copy of the URDF, the same converted meshes
    assert held.path != first.path and calls == []
    palm = glb_hand.parent / "meshes" / "palm.glb"
    os.utime(palm, ns=(palm.stat().st_atime_ns, palm.stat().st_mtime_ns + 10**9))  # the user edits one mesh
    assert loadable_urdf(glb_hand).path != first.path and [os.path.basename(c) for c in calls] == ["palm.glb"]


def test_a_copy_whose_converted_mesh_left_the_cache_is_written_again(glb_hand):
    first = loadable_urdf(glb_hand)
    converted = [Path(m.attrib["filename"]) for m in ET.parse(first.path).getroot().iter("mesh")
                 if m.attrib["filename"].endswith(".obj")]  # fmt: skip
    assert converted
    converted[0].unlink()
    again = loadable_urdf(glb_hand)
    assert again.path == first.path and converted[0].is_file()


def test_an_unwritable_cache_falls_back_to_a_temporary_folder(glb_hand, tmp_path, monkeypatch, caplog):
    """A read-only home (a container's): the hand still loads, from a temporary folder, with one warning."""
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv("HANDRETARGET_CACHE_DIR", str(tmp_path / "a_file" / "cache"))  # no folder can be made there
    with caplog.at_level(logging.WARNING):
        copy = loadable_urdf(glb_hand)
    assert copy.path.is_file() and (tmp_path / "a_file") not in copy.path.parents
    assert "cannot be written: URDF copies and converted meshes go to" in caplog.text
