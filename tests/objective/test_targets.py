"""f(d), w(d) and the S1/S2 switches on hand-made keypoints whose distances are set exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from handretarget.human.hand_model import HumanHandModel
from handretarget.objective.params import ObjectiveParams
from handretarget.objective.targets import VectorSet, build_targets, sigmoid_scale

PARAMS = ObjectiveParams(tip_weight=1.0, pair_weight=1.0, w_s1=200.0, w_s2=400.0, smoothness=0.03)  # the paper's
THUMB, INDEX, MIDDLE, RING = 4, 8, 12, 16
# (name, human tail, human head, group); s2 vectors name the positions of their fingers' s1 vectors
VECTORS = [
    ("wrist_index", 0, INDEX, "plain"),
    ("index_thumb", INDEX, THUMB, "s1"),
    ("middle_thumb", MIDDLE, THUMB, "s1"),
    ("ring_thumb", RING, THUMB, "s1"),
    ("index_middle", INDEX, MIDDLE, "s2"),
    ("index_ring", INDEX, RING, "s2"),
]
S2_FINGERS = {"index_middle": (1, 2), "index_ring": (1, 3)}
V = {name: i for i, (name, *_) in enumerate(VECTORS)}


def vector_set(R_robot_human: np.ndarray | None = None, factor: np.ndarray | None = None) -> VectorSet:
    D_human = torch.zeros(len(VECTORS), 21, dtype=torch.float64)
    for i, (_, tail, head, _) in enumerate(VECTORS):
        D_human[i, head], D_human[i, tail] = 1.0, -1.0
    return VectorSet(
        names=tuple(v[0] for v in VECTORS),
        D_robot=torch.zeros(len(VECTORS), 2, dtype=torch.float64),  # unused by build_targets
        D_human=D_human,
        R_robot_human=torch.tensor(np.eye(3) if R_robot_human is None else R_robot_human, dtype=torch.float64),
        is_s1=torch.tensor([v[3] == "s1" for v in VECTORS]),
        is_s2=torch.tensor([v[3] == "s2" for v in VECTORS]),
        s2_fingers=torch.tensor([S2_FINGERS.get(v[0], (0, 0)) for v in VECTORS]),
        factor=torch.tensor(np.ones(len(VECTORS)) if factor is None else factor, dtype=torch.float64),
        floor=torch.zeros(len(VECTORS), dtype=torch.float64),
        floor_weight=torch.zeros(len(VECTORS), dtype=torch.float64),
        apart_by=torch.full((len(VECTORS),), -1, dtype=torch.long),
    )


def open_hand() -> np.ndarray:
    """(21, 3) a relaxed hand from the hand model: every fingertip several centimetres from the thumb tip."""
    return HumanHandModel().keypoints(HumanHandModel().rest_pose())


def place(p: np.ndarray, finger: int, distance: float, toward: np.ndarray) -> np.ndarray:
    """A copy with ``finger``'s tip ``distance`` metres from the thumb tip, along the unit vector ``toward``."""
    p = p.copy()
    p[finger] = p[THUMB] + distance * toward / np.linalg.norm(toward)
    return p


def targets_of(*hands: np.ndarray, vectors: VectorSet | None = None, params: ObjectiveParams = PARAMS):
    p = torch.tensor(np.stack(hands))
    return build_targets(p, vectors or vector_set(), params, torch.zeros(len(hands), 16, dtype=torch.float64))


def s_by_hand(d: float, p: ObjectiveParams = PARAMS) -> float:
    return p.s_min + (p.s_max - p.s_min) / (1.0 + math.exp(-p.k * (d - p.c)))


def test_sigmoid_scale_values() -> None:
    d = torch.tensor([0.0, 0.005, 0.02, 0.03, 0.1], dtype=torch.float64)
    expected = [s_by_hand(x) for x in d.tolist()]
    np.testing.assert_allclose(sigmoid_scale(d, PARAMS).numpy(), expected, rtol=1e-14)
    assert expected[2] == pytest.approx((PARAMS.s_min + PARAMS.s_max) / 2, rel=1e-14)  # the centre c


def test_open_hand_every_vector_is_beta_d() -> None:
    t = targets_of(open_hand())
    d = t.human_distance[0].numpy()
    assert (d[[V["index_thumb"], V["middle_thumb"], V["ring_thumb"]]] > 0.03).all()
    assert not t.s1_active.any() and not t.s2_active.any()
    np.testing.assert_array_equal(t.weight.numpy(), 1.0)
    np.testing.assert_array_equal(t.angle_weight.numpy(), PARAMS.lam)
    np.testing.assert_allclose(t.target.norm(dim=-1)[0].numpy(), PARAMS.beta * d, rtol=1e-14)
    r_star = np.array([open_hand()[head] - open_hand()[tail] for _, tail, head, _ in VECTORS])
    np.testing.assert_allclose(t.target[0].numpy(), PARAMS.beta * r_star, rtol=1e-13)
    np.testing.assert_allclose(t.direction[0].numpy(), r_star / d[:, None], rtol=1e-13)


def test_one_finger_pinching_activates_its_s1_only() -> None:
    p = open_hand()
    p = place(p, INDEX, 0.005, p[INDEX] - p[THUMB])
    t = targets_of(p)
    i = V["index_thumb"]
    assert t.human_distance[0, i].item() == pytest.approx(0.005, rel=1e-12)
    assert t.s1_active[0].tolist() == [False, True, False, False, False, False]
    assert not t.s2_active.any()  # one finger pinching: index_middle and index_ring stay plain
    assert t.weight[0, i].item() == PARAMS.w_s1 == 200.0
    # the angle of a closing pinch means nothing: its term is dropped there and kept everywhere else
    assert t.angle_weight[0].tolist() == [PARAMS.lam, 0.0, PARAMS.lam, PARAMS.lam, PARAMS.lam, PARAMS.lam]
    assert t.target[0, i].norm().item() == pytest.approx(s_by_hand(0.005) * 0.005, rel=1e-12)
    np.testing.assert_allclose(t.target[0, i].numpy(), s_by_hand(0.005) * (p[THUMB] - p[INDEX]), rtol=1e-12)
    for name in ("index_middle", "index_ring", "middle_thumb"):
        j = V[name]
        assert t.weight[0, j].item() == 1.0
        assert t.target[0, j].norm().item() == pytest.approx(PARAMS.beta * t.human_distance[0, j].item(), rel=1e-13)


def test_epsilon_is_inclusive_and_the_switch_is_sharp() -> None:
    p = open_hand()
    toward = p[INDEX] - p[THUMB]
    t = targets_of(place(p, INDEX, PARAMS.epsilon * (1 - 1e-9), toward), place(p, INDEX, PARAMS.epsilon * 1.01, toward))
    i = V["index_thumb"]
    assert t.s1_active[:, i].tolist() == [True, False]
    assert t.weight[:, i].tolist() == [200.0, 1.0]
    np.testing.assert_allclose(
        t.target[:, i].norm(dim=-1).numpy(),
        [s_by_hand(0.03) * 0.03, PARAMS.beta * 0.0303],
        rtol=1e-8,
    )


def test_two_fingers_pinching_activate_their_s2() -> None:
    p = open_hand()
    p = place(p, INDEX, 0.005, p[INDEX] - p[THUMB])
    p = place(p, MIDDLE, 0.008, p[MIDDLE] - p[THUMB])
    t = targets_of(p)
    assert t.s1_active[0].tolist() == [False, True, True, False, False, False]
    assert t.s2_active[0].tolist() == [False, False, False, False, True, False]
    j = V["index_middle"]
    assert t.weight[0, j].item() == PARAMS.w_s2 == 400.0
    assert t.angle_weight[0].tolist() == [PARAMS.lam, 0.0, 0.0, PARAMS.lam, 0.0, PARAMS.lam]
    assert t.target[0, j].norm().item() == pytest.approx(PARAMS.eta, rel=1e-12)
    direction = (p[MIDDLE] - p[INDEX]) / np.linalg.norm(p[MIDDLE] - p[INDEX])
    np.testing.assert_allclose(t.target[0, j].numpy(), PARAMS.eta * direction, rtol=1e-12)
    # the ring does not pinch: index_ring stays beta·d with weight 1
    k = V["index_ring"]
    assert t.weight[0, k].item() == 1.0
    assert t.target[0, k].norm().item() == pytest.approx(PARAMS.beta * t.human_distance[0, k].item(), rel=1e-13)
    assert t.target[0, V["middle_thumb"]].norm().item() == pytest.approx(s_by_hand(0.008) * 0.008, rel=1e-12)


def test_frames_are_independent() -> None:
    p_open = open_hand()
    p_pinch = place(p_open, INDEX, 0.005, p_open[INDEX] - p_open[THUMB])
    t = targets_of(p_open, p_pinch, p_open)
    assert t.s1_active[:, V["index_thumb"]].tolist() == [False, True, False]
    single = targets_of(p_pinch)
    torch.testing.assert_close(t.target[1], single.target[0], rtol=0.0, atol=0.0)


def test_robot_human_rotation_turns_targets() -> None:
    R = Rotation.from_euler("xyz", [0.3, -0.5, 1.1]).as_matrix()
    p = open_hand()
    plain, turned = targets_of(p), targets_of(p, vectors=vector_set(R))
    np.testing.assert_allclose(turned.target[0].numpy(), plain.target[0].numpy() @ R.T, atol=1e-15)
    np.testing.assert_allclose(turned.human_distance.numpy(), plain.human_distance.numpy(), rtol=1e-14)


def test_zero_length_human_vector_gives_zero_direction_not_nan() -> None:
    p = open_hand()
    p[INDEX] = p[THUMB]
    t = targets_of(p)
    i = V["index_thumb"]
    for field in (t.target, t.direction, t.weight, t.human_distance):
        assert torch.isfinite(field).all()
    assert t.human_distance[0, i].item() == 0.0
    np.testing.assert_array_equal(t.direction[0, i].numpy(), 0.0)
    np.testing.assert_array_equal(t.target[0, i].numpy(), 0.0)
    assert t.s1_active[0, i] and t.weight[0, i].item() == 200.0


def test_numpy_and_torch_targets_agree() -> None:
    p = open_hand()
    p = place(p, INDEX, 0.005, p[INDEX] - p[THUMB])
    p = place(p, MIDDLE, 0.02, p[MIDDLE] - p[THUMB])
    hands = np.stack([p, open_hand()])
    t_torch = targets_of(*hands)
    t_np = build_targets(hands, vector_set().numpy(), PARAMS, np.zeros((2, 16)))
    for name in ("target", "weight", "angle_weight", "direction", "human_distance", "s1_active", "s2_active"):
        np.testing.assert_allclose(getattr(t_np, name), getattr(t_torch, name).numpy(), rtol=1e-15, err_msg=name)
    assert t_np.s2_active.any()


def test_per_vector_factor_scales_both_weights() -> None:
    p = open_hand()[None]
    factor = np.linspace(0.25, 2.0, len(VECTORS))
    plain = build_targets(p, vector_set().numpy(), ObjectiveParams(), np.zeros((1, 16)))
    scaled = build_targets(p, vector_set(factor=factor).numpy(), ObjectiveParams(), np.zeros((1, 16)))
    np.testing.assert_allclose(scaled.weight, plain.weight * factor)
    np.testing.assert_allclose(scaled.angle_weight, plain.angle_weight * factor)
    np.testing.assert_array_equal(scaled.target, plain.target)


def test_a_keep_apart_pair_is_off_while_its_fingers_pinch(right_retargeter, synthetic_sequences) -> None:
    """The thumb–index pinch of the synthetic sequence turns off no pair (none joins thumb and index); a frame
    where the middle pinches the thumb turns off the thumb–middle pairs, and only those."""
    v = right_retargeter.vectors.numpy()
    apart = v.floor > 0
    pinch = synthetic_sequences["pinch"][58:59]
    t = build_targets(pinch, v, right_retargeter.config.objective, np.zeros((1, 16)))
    assert t.s1_active.any() and (t.weight[0, apart] == v.floor_weight[apart]).all()
    p = open_hand()[None].copy()
    p[0, 12] = p[0, 4] + [0.0, 0.005, 0.0]  # the middle tip 5 mm from the thumb tip
    t = build_targets(p, v, right_retargeter.config.objective, np.zeros((1, 16)))
    middle_thumb = list(v.names).index("middle_thumb")
    off = apart & (t.weight[0] == 0)
    assert t.s1_active[0, middle_thumb] and off.any()
    assert (v.apart_by[off] == middle_thumb).all() and (t.weight[0, apart & ~off] > 0).all()
