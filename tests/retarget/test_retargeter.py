"""Acceptance tests for the vector retargeter: self-consistency, pinch, invariance, the left hand, joint limits,
determinism, bad input, smoothness toward the previous frame, the session's filter, keep-apart pairs."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from handretarget.config import load_config
from handretarget.errors import ConfigError, InvalidInput, UnknownRobot
from handretarget.human.hand_model import pose_sequence
from handretarget.retarget.vector import Retargeter
from handretarget.retarget.vector_config import VectorConfig
from handretarget.robot.kinematics import forward_points

MIRROR_X = np.array([-1.0, 1.0, 1.0])
N_CONSISTENCY = 200
PINCH_FRAME = 51  # of pose_sequence("pinch", 120): thumb–index gap 5.2 mm, set to exactly 5 mm below
PINCH_LIMIT_M = 0.015
# "compiled" is what "auto" picks on a CPU; "torch" is the reference path (and the one for GPUs). The
# acceptance tests run on both; the long streaming runs only on the fast one (tests/solver/test_compiled.py
# holds the two paths to the same answers).
BACKENDS = ["compiled", "torch"]


def jitter(q: np.ndarray) -> float:
    """Mean |Δ²q| (rad) of a (T, N) joint trajectory: how much it shakes from frame to frame."""
    return float(np.abs(np.diff(q, n=2, axis=0)).mean())


def with_objective(name: str, backend: str = "auto", **changes) -> Retargeter:
    """The named config with some objective fields changed (load_config's override replaces the whole block)."""
    base = load_config(VectorConfig, name)
    objective = {**base.objective.model_dump(), **changes}
    return Retargeter(load_config(VectorConfig, name, objective=objective), backend=backend)


def rigid_motion(p: np.ndarray, seed: int) -> np.ndarray:
    """(T, 21, 3) → each frame turned and moved by its own random rigid motion (a moving camera)."""
    R = Rotation.random(p.shape[0], random_state=seed).as_matrix()
    t = np.random.default_rng(seed).uniform(-0.5, 0.5, size=(p.shape[0], 1, 3))
    return np.einsum("tij,tkj->tki", R, p) + t


def stream(session, keypoints: np.ndarray, **kwargs) -> list:
    return [session.retarget(p, **kwargs) for p in keypoints]


def within_limits(r: Retargeter, q: np.ndarray) -> bool:
    return bool(np.all(q >= r.lower) and np.all(q <= r.upper))


def link_distance(r: Retargeter, qpos: np.ndarray, a: str, b: str) -> np.ndarray:
    """(T,) metres between two robot links at qpos (T, N)."""
    p, _, _ = forward_points(r.model, torch.as_tensor(np.atleast_2d(qpos), dtype=r.dtype), jacobian=False)
    names = r.model.link_names
    return (p[:, names.index(a)] - p[:, names.index(b)]).norm(dim=-1).cpu().numpy()


def pinch_links(r: Retargeter) -> tuple[str, str]:
    """(finger tip, thumb tip) of the s1 vector the human index→thumb pair drives."""
    (spec,) = [v for v in r.config.vectors if v.group == "s1" and v.human == (8, 4)]
    return spec.links


# -- self-consistency --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def consistency():
    """Random robot postures turned into human keypoints whose target vectors are exactly the robot's (without
    keep-apart pairs, which a random posture may break: then it would not be the minimum)."""
    r = with_objective("allegro_right", beta=1.0, epsilon=1e-6)
    r = Retargeter(r.config.model_copy(update={"keep_apart": ()}))
    u = np.random.default_rng(0).uniform(size=(N_CONSISTENCY, len(r.joint_names)))
    q_true = r.lower + u * (r.upper - r.lower)
    p_wrist_links, _, _ = forward_points(r.model, torch.tensor(q_true), jacobian=False)
    keypoint_link: dict[int, str] = {}
    for v in r.config.vectors:
        for k, link in zip(v.human, v.links, strict=True):
            assert keypoint_link.setdefault(k, link) == link, f"keypoint {k} drives two links"
    kp = np.zeros((N_CONSISTENCY, 21, 3))
    for k, link in keypoint_link.items():
        kp[:, k] = p_wrist_links[:, r.model.link_names.index(link)].numpy()
    kp = kp @ r.vectors.R_robot_human.numpy()  # human = R_robot_humanᵀ · robot, so that r* = robot vector
    r_true = r.objective.robot_vectors(torch.tensor(q_true)).numpy()
    targets = r.targets(torch.tensor(kp), torch.zeros(N_CONSISTENCY, 16, dtype=torch.float64))
    np.testing.assert_allclose(targets.target.numpy(), r_true, atol=1e-14)  # the premise of the test
    assert not targets.s1_active.any()
    return r, kp, r_true


def vector_errors(r: Retargeter, qpos: np.ndarray, r_true: np.ndarray) -> np.ndarray:
    """(T,) the largest distance (m) between a recovered and a true robot vector, per sample."""
    r_found = r.objective.robot_vectors(torch.tensor(qpos)).numpy()
    return np.linalg.norm(r_found - r_true, axis=-1).max(-1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_self_consistency_three_starts(consistency, backend: str) -> None:
    r, kp, r_true = consistency
    r = Retargeter(r.config, backend=backend)
    res = r.retarget_batch(kp, frame="wrist", n_starts=3)
    err = vector_errors(r, res.qpos, r_true)
    share = float((err < 1e-3).mean())
    print(
        f"self-consistency ({backend}), 3 starts: {share:.1%} within 1 mm, max error {err.max() * 1e3:.2f} mm, "
        f"converged {res.converged.mean():.1%}"
    )
    assert within_limits(r, res.qpos)
    assert share >= 0.95
    assert res.converged.mean() >= 0.95


def test_self_consistency_one_start_misses_are_true_local_minima(consistency) -> None:
    """One cold start (the default) reaches 95 % too; every miss it calls converged is a KKT point (a miss
    may also be honestly unconverged), and the best of three starts is never worse (the rest pose is its
    first start)."""
    r, kp, r_true = consistency
    one = r.retarget_batch(kp, frame="wrist", n_starts=1)
    three = r.retarget_batch(kp, frame="wrist", n_starts=3)
    err = vector_errors(r, one.qpos, r_true)
    share = float((err < 1e-3).mean())
    print(f"self-consistency, 1 start: {share:.1%} within 1 mm, max error {err.max() * 1e3:.2f} mm")
    miss = (err >= 1e-3) & one.converged
    if miss.any():
        q = torch.tensor(one.qpos[miss])
        targets = r.targets(torch.tensor(kp[miss]), torch.zeros_like(q))
        _, grad, _, _ = r.objective.derivatives(q, targets)
        lower, upper = r.model.lower, r.model.upper
        pinned = ((q <= lower + 1e-12) & (grad > 0)) | ((q >= upper - 1e-12) & (grad < 0))
        projected = (grad * ~pinned).abs().amax(-1)
        assert projected.max().item() < 1e-7, f"a miss is not stationary: projected gradient {projected.max():.1e}"
    assert (three.cost <= one.cost + 1e-12).all()
    # measured 99.5 % with the wrist→DIP vectors in the config (58.5 % with tip + PIP only)
    assert share >= 0.95


# -- pinch -------------------------------------------------------------------------------------------------
def pinch_hand(gap: float) -> np.ndarray:
    """(13, 21, 3) right hand, wrist frame: a pinch closing, ending with the thumb tip ``gap`` m from the index
    tip (keypoint 4 moved along 8 → 4)."""
    seq = pose_sequence("pinch", 120)[PINCH_FRAME - 12 : PINCH_FRAME + 1].copy()
    d = seq[-1, 4] - seq[-1, 8]
    seq[-1, 4] = seq[-1, 8] + gap * d / np.linalg.norm(d)
    return seq


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("gap", [0.005, 0.0])
@pytest.mark.parametrize("side", ["right", "left"])
def test_pinch_closes_robot_pinch(load_retargeter, side: str, gap: float, backend: str) -> None:
    seq = pinch_hand(gap)
    assert np.linalg.norm(seq[-1, 4] - seq[-1, 8]) == pytest.approx(gap, abs=1e-15)
    r = load_retargeter(f"allegro_{side}_pinch", backend)
    if side == "right":
        frame = "wrist"
        assert pinch_links(r) == ("link_3.0_tip", "link_15.0_tip")
    else:  # a left hand seen by a camera: the mirrored right hand, moved
        frame, seq = "world", rigid_motion(seq, seed=3) * MIRROR_X
    finger, thumb = pinch_links(r)
    batch = r.retarget_batch(seq[-1:], frame=frame)
    r.reset()
    cold = r.retarget(seq[-1], frame=frame)
    held = np.concatenate([seq, np.repeat(seq[-1:], 10, axis=0)])  # the pinch held a third of a second
    approach = stream(r.new_session(), held, frame=frame)[-1]
    distances = {
        "batch": link_distance(r, batch.qpos, finger, thumb)[0],
        "stream cold": link_distance(r, cold.qpos, finger, thumb)[0],
        "stream approach": link_distance(r, approach.qpos, finger, thumb)[0],
    }
    print(
        f"{side} pinch ({backend}), human gap {gap * 1e3:.0f} mm: robot {finger}–{thumb} "
        + ", ".join(f"{k} {v * 1e3:.2f} mm" for k, v in distances.items())
    )
    for q in (batch.qpos[0], cold.qpos, approach.qpos):
        assert np.isfinite(q).all() and within_limits(r, q)
    assert max(distances.values()) <= PINCH_LIMIT_M
    # the open hand 12 frames earlier (gap ~6 cm) keeps the robot pinch open: the test can tell them apart
    assert link_distance(r, r.retarget_batch(seq[:1], frame=frame).qpos, finger, thumb)[0] > 0.03


# -- invariance --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", BACKENDS)
def test_rigid_motion_of_input_leaves_batch_output_unchanged(load_retargeter, synthetic_sequences, backend) -> None:
    right_retargeter = load_retargeter("allegro_right", backend)
    x = np.concatenate([seq[::3] for seq in synthetic_sequences.values()])  # 120 frames, all poses
    a = right_retargeter.retarget_batch(x, frame="world")
    b = right_retargeter.retarget_batch(rigid_motion(x, seed=1), frame="world")
    diff = np.abs(a.qpos - b.qpos).max()
    print(f"invariance ({backend}), batch: max |Δq| {diff:.2e} rad over {len(x)} frames")
    assert diff < 1e-4
    assert np.abs(a.qpos).max() > 0.5  # a non-trivial answer


@pytest.mark.parametrize("backend", BACKENDS)
def test_rigid_motion_of_input_leaves_streaming_output_unchanged(load_retargeter, synthetic_sequences, backend) -> None:
    right_retargeter = load_retargeter("allegro_right", backend)
    x = synthetic_sequences["pinch"][40:70]  # through the pinch, where the problem is worst conditioned
    right_retargeter.reset()
    a = np.array([res.qpos for res in stream(right_retargeter, x, frame="world")])
    right_retargeter.reset()
    b = np.array([res.qpos for res in stream(right_retargeter, rigid_motion(x, seed=2), frame="world")])
    diff = np.abs(a - b).max()
    print(f"invariance ({backend}), streaming: max |Δq| {diff:.2e} rad over {len(x)} frames")
    assert diff < 1e-4


# -- left hand ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("source", ["synthetic", "shared"])
def test_left_hand_on_mirrored_right_hand(left_retargeter, synthetic_sequences, request, source: str) -> None:
    if source == "synthetic":
        x = np.concatenate(list(synthetic_sequences.values()))
    else:
        x = request.getfixturevalue("shared_trajectory")
    p_world = rigid_motion(x, seed=4) * MIRROR_X
    res = left_retargeter.retarget_batch(p_world, frame="world")
    print(f"left hand ({source}, {len(x)} frames): converged {res.converged.mean():.1%}")
    assert np.isfinite(res.qpos).all() and within_limits(left_retargeter, res.qpos)
    assert res.converged.mean() >= 0.95


# -- joint limits ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def streamed_synthetic(right_retargeter, synthetic_sequences) -> dict[str, np.ndarray]:
    """{kind: (120, N)} streaming answers of the default config, one fresh session per sequence."""
    return {
        kind: np.array([res.qpos for res in stream(right_retargeter.new_session(), seq, frame="wrist")])
        for kind, seq in synthetic_sequences.items()
    }


def test_limits_hold_over_synthetic_sequences(right_retargeter, synthetic_sequences, streamed_synthetic) -> None:
    x = np.concatenate(list(synthetic_sequences.values()))
    batch = right_retargeter.retarget_batch(x, frame="wrist").qpos
    streamed = np.concatenate(list(streamed_synthetic.values()))
    for q in (batch, streamed):
        assert np.isfinite(q).all() and within_limits(right_retargeter, q)
    at_bound = np.isclose(streamed, right_retargeter.lower) | np.isclose(streamed, right_retargeter.upper)
    assert at_bound.any()  # the limits are reached, so holding them is tested
    print(
        "synthetic mean |Δ²q| (rad): "
        + ", ".join(f"{k} stream {jitter(q):.4f}" for k, q in streamed_synthetic.items())
        + f"; batch {np.mean([jitter(batch[i * 120 : (i + 1) * 120]) for i in range(3)]):.4f}"
    )


def test_limits_hold_over_shared_trajectory(right_retargeter, shared_trajectory) -> None:
    batch = right_retargeter.retarget_batch(shared_trajectory, frame="wrist")
    results = stream(right_retargeter.new_session(), shared_trajectory, frame="wrist")
    streamed = np.array([res.qpos for res in results])
    print(
        f"shared trajectory ({len(shared_trajectory)} frames): mean |Δ²q| batch {jitter(batch.qpos):.4f}, "
        f"stream {jitter(streamed):.4f} rad; converged batch {batch.converged.mean():.1%}, "
        f"stream {np.mean([res.converged for res in results]):.1%}"
    )
    for q in (batch.qpos, streamed):
        assert np.isfinite(q).all() and within_limits(right_retargeter, q)
    assert batch.converged.mean() >= 0.95


# -- determinism -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", BACKENDS)
def test_same_input_same_output(load_retargeter, synthetic_sequences, backend: str) -> None:
    right_retargeter = load_retargeter("allegro_right", backend)
    x = synthetic_sequences["wave"][::4]
    a, b = right_retargeter.retarget_batch(x), right_retargeter.retarget_batch(x)
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.cost, b.cost)
    runs = []
    for _ in range(2):
        right_retargeter.reset()
        runs.append(stream(right_retargeter, x[:15]))
    for first, second in zip(*runs, strict=True):
        np.testing.assert_array_equal(first.qpos, second.qpos)
        assert (first.cost, first.iterations, first.converged) == (second.cost, second.iterations, second.converged)
    # warm starts matter: without reset() the second pass starts elsewhere, so reset() is really tested
    again = stream(right_retargeter, x[:1])[0]
    assert not np.array_equal(again.qpos, runs[0][0].qpos)


# -- bad input ---------------------------------------------------------------------------------------------
def _hand() -> np.ndarray:
    return pose_sequence("open_close", 10)[3]


def _nan() -> np.ndarray:
    p = _hand()
    p[6, 1] = np.nan
    return p


def _inf() -> np.ndarray:
    p = _hand()
    p[20, 0] = -np.inf
    return p


BAD_INPUTS = {  # case: (one bad hand, keyword arguments, message of retarget, message of retarget_batch)
    "nan": (_nan, {}, r"NaN or inf \(first: frame 0, keypoint 6\)", r"NaN or inf \(first: frame 1, keypoint 6\)"),
    "inf": (_inf, {}, r"NaN or inf \(first: frame 0, keypoint 20\)", r"NaN or inf \(first: frame 1, keypoint 20\)"),
    "wrong_shape": (
        lambda: _hand()[:, :2],
        {},
        r"expected shape \(21, 3\) or \(T, 21, 3\), got \(21, 2\)",
        r"got \(2, 21, 2\)",
    ),
    "20_keypoints": (lambda: _hand()[:20], {}, r"expected 21 keypoints per hand, got 20", r"got 20"),
    "image_without_size": (_hand, {"landmarks": "image"}, r"image_size: required with image landmarks", None),
    "unknown_frame": (_hand, {"frame": "camera"}, r"frame: 'camera' is not one of \['world', 'wrist'\]", None),
    "unknown_landmarks": (_hand, {"landmarks": "pixels"}, r"landmarks: 'pixels' is not one of", None),
}


@pytest.mark.parametrize("case", BAD_INPUTS, ids=BAD_INPUTS)
def test_bad_input_streaming_then_recovers(right_retargeter, case: str) -> None:
    make, kwargs, match, _ = BAD_INPUTS[case]
    seq = pose_sequence("open_close", 10)
    fresh = right_retargeter.new_session()
    expected = [fresh.retarget(seq[0]).qpos, fresh.retarget(seq[1]).qpos]
    right_retargeter.reset()
    first = right_retargeter.retarget(seq[0])
    with pytest.raises(InvalidInput, match=match):
        right_retargeter.retarget(make(), **kwargs)
    second = right_retargeter.retarget(seq[1])  # the failed call left the warm start alone
    np.testing.assert_array_equal(first.qpos, expected[0])
    np.testing.assert_array_equal(second.qpos, expected[1])


@pytest.mark.parametrize("case", BAD_INPUTS, ids=BAD_INPUTS)
def test_bad_input_batch_then_recovers(right_retargeter, case: str) -> None:
    make, kwargs, stream_match, match = BAD_INPUTS[case]
    seq = pose_sequence("open_close", 10)[::3]
    expected = right_retargeter.retarget_batch(seq).qpos
    bad = make()
    batch = np.stack([_hand(), bad]) if bad.shape == (21, 3) else np.stack([bad, bad])  # the bad hand is frame 1
    with pytest.raises(InvalidInput, match=match or stream_match):
        right_retargeter.retarget_batch(batch, **kwargs)
    np.testing.assert_array_equal(right_retargeter.retarget_batch(seq).qpos, expected)


def test_streaming_rejects_a_batch(right_retargeter) -> None:
    right_retargeter.reset()
    with pytest.raises(InvalidInput, match=r"the streaming path takes one hand \(21, 3\)"):
        right_retargeter.retarget(pose_sequence("open_close", 3))
    fresh = right_retargeter.new_session().retarget(_hand())
    np.testing.assert_array_equal(right_retargeter.retarget(_hand()).qpos, fresh.qpos)


@pytest.mark.parametrize("n_starts", [-1, 0, 2.5, True])
def test_bad_n_starts_raises(right_retargeter, n_starts) -> None:
    with pytest.raises(InvalidInput, match="n_starts"):
        right_retargeter.retarget_batch(_hand(), n_starts=n_starts)


def test_unknown_backend_raises() -> None:
    with pytest.raises(InvalidInput, match=r"backend: 'gpu' is not one of \['auto', 'torch', 'compiled'\]"):
        Retargeter.load("allegro_right", backend="gpu")


def test_image_landmarks_equal_the_scaled_metric_hand(right_retargeter) -> None:
    """Normalised image landmarks of a hand give the answer of that hand scaled to the reference palm."""
    p_camera = rigid_motion(pose_sequence("wave", 40)[::8], seed=5)  # (5, 21, 3) metres
    width, height = 1280, 720
    p_image = p_camera * 2.0 / np.array([width, height, width]) + [0.5, 0.5, 0.0]
    palm = np.linalg.norm(p_camera[:, 9] - p_camera[:, 0], axis=-1)
    expected = right_retargeter.retarget_batch(p_camera * (0.095 / palm)[:, None, None], frame="world")
    res = right_retargeter.retarget_batch(p_image, landmarks="image", image_size=(width, height))
    np.testing.assert_allclose(res.qpos, expected.qpos, atol=1e-7)
    unscaled = right_retargeter.retarget_batch(p_camera, frame="world")  # the palm scale does matter
    assert np.abs(unscaled.qpos - expected.qpos).max() > 1e-3


# -- config errors -----------------------------------------------------------------------------------------
def test_unknown_robot_lists_known_configs() -> None:
    known = r"'allegro_left', 'allegro_left_cartesian', 'allegro_left_hybrid'"
    with pytest.raises(UnknownRobot, match=rf"'nope'.*{known}") as info:
        Retargeter.load("nope")
    assert isinstance(info.value, ConfigError) and isinstance(info.value, LookupError)


# -- streaming smoothness: s·‖q_t − q_{t−1}‖² toward the previous answer ---------------------------------
def test_streaming_smoothness_is_smoother_than_none(synthetic_sequences, streamed_synthetic) -> None:
    r = with_objective("allegro_right", smoothness=0.0)
    alone = {
        kind: np.array([res.qpos for res in stream(r.new_session(), seq, frame="wrist")])
        for kind, seq in synthetic_sequences.items()
    }
    smooth = np.mean([jitter(q) for q in streamed_synthetic.values()])
    none = np.mean([jitter(q) for q in alone.values()])
    print(f"streaming mean |Δ²q|: smoothness 0 {none:.5f}, default {smooth:.5f} rad")
    for q in alone.values():
        assert within_limits(r, q)
    assert smooth < 0.8 * none


def test_session_filter_smooths_retargeter_output(synthetic_sequences) -> None:
    r = Retargeter(load_config(VectorConfig, "allegro_right", filter={"kind": "lowpass", "alpha": 0.5}))
    results = stream(r.new_session(), synthetic_sequences["wave"][:60], frame="wrist")
    q, q_raw = np.array([res.qpos for res in results]), np.array([res.qpos_raw for res in results])
    print(f"session lowpass: mean |Δ²q| raw {jitter(q_raw):.4f} → filtered {jitter(q):.4f} rad")
    assert within_limits(r, q)
    assert jitter(q) < jitter(q_raw)
    np.testing.assert_array_equal(q[0], q_raw[0])


def test_keep_apart_pairs_keep_fingers_apart(synthetic_sequences, streamed_synthetic) -> None:
    """Streamed without its keep-apart pairs, the same config lets them overlap far more often and deeper."""
    full = Retargeter.load("allegro_right")
    none = Retargeter(full.config.model_copy(update={"keep_apart": ()}))
    floor = full.vectors.floor.numpy()
    apart = floor > 0

    def overlap(q: np.ndarray) -> np.ndarray:  # (T,) the deepest keep-apart overlap per frame, metres
        n = np.linalg.norm(full.objective.robot_vectors(torch.tensor(q)).numpy(), axis=-1)
        return np.maximum(floor - n, 0.0)[:, apart].max(-1)

    kinds = list(synthetic_sequences)
    with_pairs = np.concatenate([overlap(streamed_synthetic[k]) for k in kinds])
    without = np.concatenate(
        [overlap(np.array([r.qpos for r in stream(none.new_session(), synthetic_sequences[k], frame="wrist")]))
         for k in kinds]
    )  # fmt: skip
    print(f"frames overlapping > 2 mm: {(with_pairs > 2e-3).sum()} with pairs, {(without > 2e-3).sum()} without")
    assert (with_pairs > 2e-3).sum() < 0.5 * (without > 2e-3).sum()
    assert with_pairs.max() < without.max()
