"""Pins the project's LEAP Hand URDFs: they are what the generator writes, they carry the reference's joint
table digit for digit, every link's frame lands where the reference puts it, the left hand is the right one's
mirror image (frames and collision boxes), and PyBullet loads them with a mass on every link."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pybullet
import pytest

from handretarget.robot.urdf import read_urdf, rpy_xyz_matrix
from tests.conftest import shared_path

REPO_ROOT = Path(__file__).resolve().parents[2]
URDF_DIR = REPO_ROOT / "urdf"
GENERATOR = URDF_DIR / "make_leap.py"
REFERENCE = shared_path("reference", "leap_hand", "leap_hand_right.urdf")

HANDS = ("right", "left")
JOINT_NAMES = [str(i) for i in range(16)]
N_FIXED_JOINTS = 5  # base -> palm, four tips
N_SAMPLES = 500
FRAME_TOLERANCE_M = 1e-9  # the same numbers, the same float64 kinematics: only rounding differs
M_BASE = np.diag([1.0, -1.0, 1.0])  # the left hand is the right one reflected through the base's x-z plane

requires_reference = pytest.mark.skipif(not REFERENCE.is_file(), reason=f"reference LEAP URDF absent: {REFERENCE}")


def _project_urdf(hand: str) -> Path:
    return URDF_DIR / f"leap_hand_{hand}.urdf"


def _joint_table(urdf: Path) -> dict[str, tuple]:
    """name → (type, parent, child, xyz, rpy, axis, (lower, upper, effort, velocity)) as floats."""
    table = {}
    for e in ET.parse(urdf).getroot().findall("joint"):
        origin, axis, limit = e.find("origin"), e.find("axis"), e.find("limit")

        def floats(element, key: str, default: str = "0 0 0") -> tuple[float, ...]:
            return tuple(float(v) for v in (element.get(key, default) if element is not None else default).split())

        limits = None if limit is None else tuple(float(limit.get(k)) for k in ("lower", "upper", "effort", "velocity"))
        table[e.get("name")] = (
            e.get("type"), e.find("parent").get("link"), e.find("child").get("link"),
            floats(origin, "xyz"), floats(origin, "rpy"), None if axis is None else floats(axis, "xyz"), limits,
        )  # fmt: skip
    return table


def _frames(urdf: Path, q: np.ndarray) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(link names, p_base_link (B, L, 3), R_base_link (B, L, 3, 3)) at q (B, 16) in JOINT_NAMES order: the
    URDF's tree walked in float64 (its origins as ``read_urdf`` parses them, Rodrigues about each axis)."""
    root, links, joints = read_urdf(urdf)
    by_child = {j.child: j for j in joints}
    column = {name: i for i, name in enumerate(JOINT_NAMES)}
    T = {root: np.broadcast_to(np.eye(4), (len(q), 4, 4))}

    def pose(link: str) -> np.ndarray:
        if link not in T:
            j = by_child[link]
            T_link = pose(j.parent) @ j.T_parent_joint.numpy()
            if j.movable:
                a = j.axis.numpy() / np.linalg.norm(j.axis.numpy())
                K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
                theta = q[:, column[j.name], None, None]
                M = np.broadcast_to(np.eye(4), T_link.shape).copy()
                M[:, :3, :3] = np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K)
                T_link = T_link @ M
            T[link] = T_link
        return T[link]

    names = sorted(links)
    frames = np.stack([pose(link) for link in names], axis=1)
    return names, frames[..., :3, 3], frames[..., :3, :3]


def _random_q(urdf: Path, seed: int) -> np.ndarray:
    lower, upper = zip(*(_joint_table(urdf)[j][6][:2] for j in JOINT_NAMES), strict=True)
    u = np.random.default_rng(seed).uniform(size=(N_SAMPLES, len(JOINT_NAMES)))
    return np.array(lower) + u * (np.array(upper) - np.array(lower))


def test_committed_urdfs_match_generator(tmp_path: Path) -> None:
    """A hand edit to a URDF, or a generator change without regenerating, must not slip in."""
    subprocess.run([sys.executable, str(GENERATOR), "--out-dir", str(tmp_path)], check=True)
    for hand in HANDS:
        name = f"leap_hand_{hand}.urdf"
        assert (tmp_path / name).read_text(encoding="utf-8") == _project_urdf(hand).read_text(encoding="utf-8"), (
            f"urdf/{name} is stale: run python urdf/make_leap.py"
        )


@pytest.mark.parametrize("hand", HANDS)
def test_primitives_only_and_an_inertial_on_every_link(hand: str) -> None:
    robot = ET.parse(_project_urdf(hand)).getroot()
    assert "<mesh" not in _project_urdf(hand).read_text(encoding="utf-8")
    links = robot.findall("link")
    assert len(links) == 1 + 1 + 4 * 4 + 4  # base, palm, four links per finger, four tips
    missing = [link.get("name") for link in links if link.find("inertial") is None]
    assert missing == []
    assert all(float(link.find("inertial/mass").get("value")) > 0 for link in links)


@requires_reference
def test_right_joint_table_and_links_are_the_reference_ones() -> None:
    """Names, tree, origins, axes and limits as the reference writes them, so one config fits both files."""
    ours, reference = _joint_table(_project_urdf("right")), _joint_table(REFERENCE)
    assert list(ours) == list(reference)  # the same joints in the same order (the chains list "0" before "1")
    for name, row in reference.items():
        assert ours[name] == row, name
    _, links_ours, _ = read_urdf(_project_urdf("right"))
    _, links_reference, _ = read_urdf(REFERENCE)
    assert sorted(links_ours) == sorted(links_reference)


@requires_reference
def test_every_right_link_frame_matches_the_reference() -> None:
    q = _random_q(REFERENCE, seed=0)
    names, p_ours, R_ours = _frames(_project_urdf("right"), q)
    names_reference, p_reference, R_reference = _frames(REFERENCE, q)
    assert names == names_reference and len(names) == 22
    error_m = np.linalg.norm(p_ours - p_reference, axis=-1).max()
    print(f"leap right: max link-frame position error over {N_SAMPLES} configs = {error_m:.2e} m")
    assert error_m < FRAME_TOLERANCE_M
    assert np.abs(R_ours - R_reference).max() < 1e-9
    assert np.linalg.norm(p_ours, axis=-1).max() > 0.2  # the fingertips are out there: the test sees them


def test_left_hand_is_the_right_hand_mirrored() -> None:
    """Same names and joint angles → every link frame reflected; each link frame below the root is reflected
    in its own x (M_base R M_x), so points on a finger's centre line (x = 0) keep their coordinates."""
    q = _random_q(_project_urdf("right"), seed=1)
    names, p_right, R_right = _frames(_project_urdf("right"), q)
    names_left, p_left, R_left = _frames(_project_urdf("left"), q)
    assert names == names_left
    np.testing.assert_allclose(p_left, p_right @ M_BASE, atol=1e-12)
    below_root = [k for k, name in enumerate(names) if name != "base"]
    M_link = np.diag([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(R_left[:, below_root], M_BASE @ R_right[:, below_root] @ M_link, atol=1e-12)
    assert np.abs(p_right[..., 1]).max() > 0.15  # the hand reaches well off the mirror plane
    right, left = _joint_table(_project_urdf("right")), _joint_table(_project_urdf("left"))
    assert all(right[j][6] == left[j][6] for j in JOINT_NAMES)  # the same limits


def _collision_boxes(urdf: Path) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """link → [(T_link_box (4, 4), size (3,))] of its collision boxes, in file order."""
    boxes = {}
    for link in ET.parse(urdf).getroot().findall("link"):
        rows = []
        for c in link.findall("collision"):
            o = c.find("origin")
            xyz = [float(v) for v in o.get("xyz").split()]
            rpy = [float(v) for v in o.get("rpy").split()]
            size = np.array([float(v) for v in c.find("geometry/box").get("size").split()])
            rows.append((rpy_xyz_matrix(rpy, xyz).numpy(), size))
        boxes[link.get("name")] = rows
    return boxes


def test_left_collision_boxes_are_the_right_ones_mirrored() -> None:
    """Each box's centre reflected, its axes the reflected ones up to sign (a box is symmetric), same size."""
    q = _random_q(_project_urdf("right"), seed=2)[:20]
    names, p_right, R_right = _frames(_project_urdf("right"), q)
    _, p_left, R_left = _frames(_project_urdf("left"), q)
    boxes_right, boxes_left = _collision_boxes(_project_urdf("right")), _collision_boxes(_project_urdf("left"))
    n_boxes = 0
    for k, link in enumerate(names):
        for (T_r, size_r), (T_l, size_l) in zip(boxes_right[link], boxes_left[link], strict=True):
            np.testing.assert_array_equal(size_r, size_l)
            c_right = p_right[:, k] + np.einsum("bij,j->bi", R_right[:, k], T_r[:3, 3])
            c_left = p_left[:, k] + np.einsum("bij,j->bi", R_left[:, k], T_l[:3, 3])
            np.testing.assert_allclose(c_left, c_right @ M_BASE, atol=1e-12)
            axes_right = M_BASE @ R_right[:, k] @ T_r[:3, :3]
            axes_left = R_left[:, k] @ T_l[:3, :3]
            np.testing.assert_allclose(np.abs(np.einsum("bji,bji->bi", axes_left, axes_right)), 1.0, atol=1e-9)
            n_boxes += 1
    assert n_boxes == 71


@requires_reference
@pytest.mark.parametrize(("link", "mesh"), [("fingertip", "white_tip.obj"), ("thumb_fingertip", "white_tip_thumb.obj")])
def test_fingertip_pads_are_boxes_of_the_reference_meshes_extent(link: str, mesh: str) -> None:
    """The reference's one mesh collision shape per fingertip becomes the box that bounds it (±0.5 mm)."""
    vertices = np.array(
        [line.split()[1:4] for line in (REFERENCE.parent / "meshes" / "collision" / mesh).read_text().splitlines()
         if line.startswith("v ")], dtype=float,
    )  # fmt: skip
    T_link_box, size = _collision_boxes(_project_urdf("right"))[link][-1]
    lo, hi = T_link_box[:3, 3] - size / 2, T_link_box[:3, 3] + size / 2
    np.testing.assert_allclose(lo, vertices.min(0), atol=5e-4)
    np.testing.assert_allclose(hi, vertices.max(0), atol=5e-4)


@pytest.mark.parametrize("hand", HANDS)
def test_pybullet_loads_urdf_with_no_default_masses(hand: str) -> None:
    """16 revolute joints, and no link left to PyBullet's 1 kg default (the joints could not hold it up)."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(_project_urdf(hand)), useFixedBase=True, physicsClientId=client)
        n = pybullet.getNumJoints(body, physicsClientId=client)
        infos = [pybullet.getJointInfo(body, j, physicsClientId=client) for j in range(n)]
        masses = [pybullet.getDynamicsInfo(body, j, physicsClientId=client)[0] for j in range(-1, n)]
    finally:
        pybullet.disconnect(client)
    revolute = [info[1].decode() for info in infos if info[2] == pybullet.JOINT_REVOLUTE]
    fixed = [info[1].decode() for info in infos if info[2] == pybullet.JOINT_FIXED]
    assert sorted(revolute, key=int) == JOINT_NAMES
    assert len(fixed) == N_FIXED_JOINTS
    assert max(masses) < 0.3  # the palm, 0.237 kg, is the heaviest
