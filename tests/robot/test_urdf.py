"""Pins the project's Allegro URDFs: they are what the generator writes, they carry the published joint
table, their fingertips land where the reference description puts them, and PyBullet can load them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pybullet
import pytest
import pytorch_kinematics as pk
import torch

from handretarget.errors import ConfigError
from handretarget.robot.urdf import links_without_inertial, read_urdf

REPO_ROOT = Path(__file__).resolve().parents[2]
URDF_DIR = REPO_ROOT / "urdf"
GENERATOR = URDF_DIR / "make_allegro.py"
REFERENCE_DIR = REPO_ROOT / ".." / "shared" / "reference" / "allegro_hand"

HANDS = ("right", "left")
JOINT_NAMES = [f"joint_{i}.0" for i in range(16)]
# Published Allegro Hand limits (rad), joints 0..15: index, middle, ring share one row; the thumb differs.
_FINGER_LOWER = [-0.47, -0.196, -0.174, -0.227]
_FINGER_UPPER = [0.47, 1.61, 1.709, 1.618]
EXPECTED_LOWER = _FINGER_LOWER * 3 + [0.263, -0.105, -0.189, -0.162]
EXPECTED_UPPER = _FINGER_UPPER * 3 + [1.396, 1.163, 1.644, 1.719]
FRAMES_COMPARED = ("wrist", "link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip")
N_FIXED_JOINTS = 6  # palm, wrist, four tips
TIP_TOLERANCE_M = 0.5e-3
N_SAMPLES = 1000

requires_reference = pytest.mark.skipif(
    not REFERENCE_DIR.is_dir(), reason=f"reference Allegro description not present at {REFERENCE_DIR}"
)


def _project_urdf(hand: str) -> Path:
    return URDF_DIR / f"allegro_hand_{hand}.urdf"


def _chain_float64(urdf_path: Path) -> pk.chain.Chain:
    return pk.build_chain_from_urdf(urdf_path.read_bytes()).to(dtype=torch.float64)


def test_committed_urdfs_match_generator(tmp_path: Path) -> None:
    """A hand edit to a URDF, or a generator change without regenerating, must not slip in."""
    subprocess.run([sys.executable, str(GENERATOR), "--out-dir", str(tmp_path)], check=True)
    for name in [*(f"allegro_hand_{hand}.urdf" for hand in HANDS), "allegro_hand_right_coupled.urdf"]:
        assert (tmp_path / name).read_text(encoding="utf-8") == (URDF_DIR / name).read_text(
            encoding="utf-8"
        ), f"urdf/{name} is stale: run python urdf/make_allegro.py"


@pytest.mark.parametrize("hand", HANDS)
def test_urdf_has_no_meshes(hand: str) -> None:
    """Primitive geometry only: the vendor meshes are not part of this project."""
    assert "<mesh" not in _project_urdf(hand).read_text(encoding="utf-8")


@pytest.mark.parametrize("hand", HANDS)
def test_chain_joint_names_and_limits(hand: str) -> None:
    """The solver indexes joints by this order and clamps to these limits."""
    chain = _chain_float64(_project_urdf(hand))
    assert chain.get_joint_parameter_names() == JOINT_NAMES
    lower, upper = chain.get_joint_limits()
    assert lower == pytest.approx(EXPECTED_LOWER, abs=0.0)
    assert upper == pytest.approx(EXPECTED_UPPER, abs=0.0)


@requires_reference
@pytest.mark.parametrize("hand", HANDS)
def test_fingertips_match_reference(hand: str) -> None:
    """Boxes instead of meshes must not move a single frame the retargeter targets."""
    chain_project = _chain_float64(_project_urdf(hand))
    chain_reference = _chain_float64(REFERENCE_DIR / f"allegro_hand_{hand}.urdf")
    assert chain_reference.get_joint_parameter_names() == JOINT_NAMES

    lower = torch.tensor(EXPECTED_LOWER, dtype=torch.float64)
    upper = torch.tensor(EXPECTED_UPPER, dtype=torch.float64)
    generator = torch.Generator().manual_seed(0)
    u = torch.rand(N_SAMPLES, len(JOINT_NAMES), generator=generator, dtype=torch.float64)
    q = lower + (upper - lower) * u

    fk_project = chain_project.forward_kinematics(q)
    fk_reference = chain_reference.forward_kinematics(q)
    max_error_m = 0.0
    for frame in FRAMES_COMPARED:
        p_base_frame_project = fk_project[frame].get_matrix()[:, :3, 3]
        p_base_frame_reference = fk_reference[frame].get_matrix()[:, :3, 3]
        error_m = (p_base_frame_project - p_base_frame_reference).norm(dim=-1).max().item()
        max_error_m = max(max_error_m, error_m)
    print(f"allegro {hand}: max tip/wrist position error over {N_SAMPLES} configs = {max_error_m:.3e} m")
    assert max_error_m < TIP_TOLERANCE_M


@pytest.mark.parametrize("hand", HANDS)
def test_pybullet_loads_urdf(hand: str) -> None:
    """The simulator view must see the same 16 actuated joints, in order."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(_project_urdf(hand)), useFixedBase=True, physicsClientId=client)
        infos = [
            pybullet.getJointInfo(body, j, physicsClientId=client)
            for j in range(pybullet.getNumJoints(body, physicsClientId=client))
        ]
    finally:
        pybullet.disconnect(client)
    revolute = [info[1].decode() for info in infos if info[2] == pybullet.JOINT_REVOLUTE]
    fixed = [info[1].decode() for info in infos if info[2] == pybullet.JOINT_FIXED]
    assert revolute == JOINT_NAMES
    assert len(fixed) == N_FIXED_JOINTS
    assert len(infos) == len(JOINT_NAMES) + N_FIXED_JOINTS


def test_a_joint_without_parent_or_child_is_refused_by_name(tmp_path: Path) -> None:
    urdf = tmp_path / "broken.urdf"
    urdf.write_text(
        "<robot name='r'><link name='a'/><link name='b'/>"
        "<joint name='j1' type='fixed'><child link='b'/></joint></robot>"
    )
    with pytest.raises(ConfigError, match=r"<joint name='j1'> has no <parent link=\.\.\.>"):
        read_urdf(urdf)
    urdf.write_text("<robot name='r'><link name='a'/><joint name='j2' type='fixed'><parent link='a'/></joint></robot>")
    with pytest.raises(KeyError, match=r"<joint name='j2'> has no <child link=\.\.\.>"):
        links_without_inertial(urdf)
