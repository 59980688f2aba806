"""The LEAP Hand configs: they load (quoted numeric joint names, no frame warning), retarget the synthetic
sequences and the shared recording with the limits held, close a human pinch, run unchanged on the reference
URDF, and the left config behaves as the right one's mirror image."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from handretarget.config import load_config
from handretarget.retarget.vector import Retargeter
from handretarget.retarget.vector_config import VectorConfig
from handretarget.robot.kinematics import forward_points
from tests.conftest import shared_path

REFERENCE = shared_path("reference", "leap_hand", "leap_hand_right.urdf")
JOINT_NAMES = tuple(str(i) for i in range(16))
MIRROR_Y = np.array([1.0, -1.0, 1.0])  # a right hand in its wrist frame, mirrored: a left hand in its own
PINCH_FRAMES = slice(58, 62)  # of the synthetic pinch: thumb tip on index tip, gap < 5 mm


@pytest.fixture(scope="module")
def right() -> Retargeter:
    return Retargeter.load("leap_right")


@pytest.fixture(scope="module")
def left() -> Retargeter:
    return Retargeter.load("leap_left")


def within_limits(r: Retargeter, q: np.ndarray) -> bool:
    return bool(np.isfinite(q).all() and (q >= r.lower).all() and (q <= r.upper).all())


def stream(r: Retargeter, keypoints: np.ndarray, frame: str = "wrist") -> tuple[np.ndarray, np.ndarray]:
    """(qpos (T, 16), converged (T,)) of a fresh streaming session."""
    session = r.new_session()
    results = [session.retarget(p, frame=frame) for p in keypoints]
    return np.array([res.qpos for res in results]), np.array([res.converged for res in results])


def tip_distance(r: Retargeter, qpos: np.ndarray, a: str, b: str) -> np.ndarray:
    p, _, _ = forward_points(r.model, torch.as_tensor(np.atleast_2d(qpos), dtype=r.dtype), jacobian=False)
    names = r.model.link_names
    return (p[:, names.index(a)] - p[:, names.index(b)]).norm(dim=-1).cpu().numpy()


def test_configs_load_as_a_right_and_a_left_hand(right, left, caplog) -> None:
    with caplog.at_level(logging.WARNING, logger="handretarget.retarget.vector"):
        Retargeter.load("leap_right")
        Retargeter.load("leap_left")
    assert "from the human wrist frame" not in caplog.text
    assert right.config.hand == "right" and left.config.hand == "left"
    assert tuple(right.joint_names) == tuple(left.joint_names) == JOINT_NAMES
    assert right.config.urdf.name == "leap_hand_right.urdf" and left.config.urdf.name == "leap_hand_left.urdf"
    assert right.config.vectors == left.config.vectors and right.config.keep_apart == left.config.keep_apart
    assert len(right.config.keep_apart) == 213  # the groups expanded, less the three tip-to-tip pairs
    np.testing.assert_array_equal(right.lower, left.lower)
    np.testing.assert_array_equal(right.upper, left.upper)
    assert within_limits(right, right.q_rest)


def test_synthetic_sequences_converge_within_the_limits(right, synthetic_sequences) -> None:
    x = np.concatenate(list(synthetic_sequences.values()))
    batch = right.retarget_batch(x, frame="wrist")
    q_stream, converged_stream = stream(right, x)
    print(
        f"leap right, synthetic ({len(x)} frames): converged batch {batch.converged.mean():.1%}, "
        f"stream {converged_stream.mean():.1%}"
    )
    assert batch.converged.mean() >= 0.98 and converged_stream.mean() >= 0.98
    for q in (batch.qpos, q_stream):
        assert within_limits(right, q)
    at_bound = np.isclose(q_stream, right.lower) | np.isclose(q_stream, right.upper)
    assert at_bound.any()  # the limits are reached, so holding them is tested


def test_a_human_pinch_closes_the_robot_pinch(right, synthetic_sequences) -> None:
    seq = synthetic_sequences["pinch"]
    assert np.linalg.norm(seq[PINCH_FRAMES, 4] - seq[PINCH_FRAMES, 8], axis=-1).max() < 0.005
    q, _ = stream(right, seq)
    d = tip_distance(right, q, "index_tip_head", "thumb_tip_head")
    print(f"leap right pinch: robot index–thumb {d[PINCH_FRAMES].max() * 1e3:.1f} mm, open {d[0] * 1e3:.0f} mm")
    assert d[PINCH_FRAMES].max() < 0.01
    assert d[0] > 0.05  # the open hand keeps it open: the test can tell them apart


@pytest.mark.parametrize("mode", ["batch", "stream"])
def test_left_on_a_mirrored_hand_moves_as_the_right(right, left, synthetic_sequences, mode: str) -> None:
    """The left URDF and config are the right ones' mirror images, so a mirrored hand gives the same angles."""
    x = np.concatenate(list(synthetic_sequences.values()))[::2]
    if mode == "batch":
        q_right = right.retarget_batch(x, frame="wrist").qpos
        q_left = left.retarget_batch(x * MIRROR_Y, frame="wrist").qpos
    else:
        q_right, _ = stream(right, x)
        q_left, _ = stream(left, x * MIRROR_Y)
    diff = np.abs(q_left - q_right).max()
    print(f"leap left vs right ({mode}, {len(x)} frames): max |Δq| {diff:.1e} rad")
    assert diff < 1e-5
    assert np.abs(q_right).max() > 1.0  # a non-trivial answer
    assert within_limits(left, q_left)


def test_left_hand_seen_by_a_camera(left, right, synthetic_sequences) -> None:
    """World-frame input: a mirrored right hand, turned and moved frame by frame, is retargeted as the right."""
    x = synthetic_sequences["open_close"][::4]
    R = Rotation.random(len(x), random_state=5).as_matrix()
    t = np.random.default_rng(5).uniform(-0.5, 0.5, size=(len(x), 1, 3))
    p_world = (np.einsum("tij,tkj->tki", R, x) + t) * [-1.0, 1.0, 1.0]
    q_left = left.retarget_batch(p_world, frame="world").qpos
    q_right = right.retarget_batch(x, frame="world").qpos
    assert np.abs(q_left - q_right).max() < 1e-4


@pytest.mark.skipif(not REFERENCE.is_file(), reason=f"reference LEAP URDF absent: {REFERENCE}")
def test_the_right_config_runs_on_the_reference_urdf(right, synthetic_sequences) -> None:
    """``urdf:`` pointed at the reference (meshes, its own file): the same kinematics, so the same answers."""
    on_reference = Retargeter(load_config(VectorConfig, "leap_right", urdf=REFERENCE))
    assert on_reference.config.urdf == REFERENCE
    x = synthetic_sequences["wave"][::3]
    diff = np.abs(on_reference.retarget_batch(x, frame="wrist").qpos - right.retarget_batch(x, frame="wrist").qpos)
    assert diff.max() < 1e-9


def test_shared_recording_converges_on_both_hands(right, left, shared_trajectory) -> None:
    for r, x in ((right, shared_trajectory), (left, shared_trajectory * MIRROR_Y)):
        batch = r.retarget_batch(x, frame="wrist")
        sequence = r.retarget_batch(x, frame="wrist", sequence=True)
        print(
            f"{r.config.name}, recording ({len(x)} frames): converged batch {batch.converged.mean():.1%}, "
            f"sequence {sequence.converged.mean():.1%}"
        )
        assert batch.converged.mean() >= 0.98 and sequence.converged.mean() >= 0.98
        assert within_limits(r, batch.qpos) and within_limits(r, sequence.qpos)
