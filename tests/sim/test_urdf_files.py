"""What a user's URDF brings to the check: mesh files that must exist (named when they do not), and links
without inertial data (given a plausible mass instead of PyBullet's 1 kg, with a warning)."""

from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

import pybullet as pb
import pytest

from handretarget.errors import ConfigError
from handretarget.robot.urdf import links_without_inertial, missing_meshes
from handretarget.sim.hand import SimHand
from handretarget.sim.params import SimParams
from tests.conftest import shared_path

LEAP = shared_path("reference", "leap_hand", "leap_hand_right.urdf")
URDF = Path(__file__).resolve().parents[2] / "urdf" / "allegro_hand_right.urdf"


def test_a_missing_mesh_is_named_before_pybullet_tries(tmp_path) -> None:
    text = URDF.read_text().replace("<geometry>", '<geometry><mesh filename="package://hand/meshes/gone.stl"/>', 1)
    path = tmp_path / "hand.urdf"
    path.write_text(text)
    assert missing_meshes(path) == ["package://hand/meshes/gone.stl"]
    with pytest.raises(ConfigError, match=r"1 mesh file\(s\) not found, e.g. \['package://hand/meshes/gone.stl'\]"):
        SimHand(path, [f"joint_{i}.0" for i in range(16)])
    (tmp_path / "hand" / "meshes").mkdir(parents=True)
    (tmp_path / "hand" / "meshes" / "gone.stl").write_text("")
    assert missing_meshes(path) == []  # package://PKG/… found under a PKG folder beside the URDF


@pytest.mark.skipif(not LEAP.is_file(), reason="../shared reference hands absent")
def test_links_without_inertial_get_a_plausible_mass_and_a_warning(caplog) -> None:
    light = links_without_inertial(LEAP)
    assert light == ["thumb_tip_head", "index_tip_head", "middle_tip_head", "ring_tip_head"]
    assert missing_meshes(LEAP) == []
    params = SimParams()
    with caplog.at_level(logging.WARNING), SimHand(LEAP, [str(i) for i in range(16)], params) as hand:
        masses = {name: pb.getDynamicsInfo(hand.body, i, physicsClientId=hand.client)[0]
                  for i, name in hand.link_names.items()}  # fmt: skip
    assert all(masses[name] == pytest.approx(params.missing_link_mass) for name in light)
    assert "4 link(s) without <inertial>" in caplog.text


@pytest.mark.skipif(not LEAP.is_file(), reason="../shared reference hands absent")
def test_pybullet_warnings_go_to_stderr_not_into_json_stdout() -> None:
    """PyBullet prints 'No inertial data for link' for the LEAP URDF from C, on stdout; loading it through
    SimHand must leave stdout to the caller's JSON, and say it once on stderr instead of once a link."""
    script = (
        "import json; from handretarget.sim.hand import SimHand\n"
        f"with SimHand({str(LEAP)!r}, [str(i) for i in range(16)]): pass\n"
        "print(json.dumps({'ok': True}))"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         cwd=Path(__file__).resolve().parents[2])  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout == '{"ok": true}\n'
    assert "No inertial data for link" not in out.stderr
    assert "4 link(s) without <inertial> (thumb_tip_head, index_tip_head" in out.stderr, out.stderr
