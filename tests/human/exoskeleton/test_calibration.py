"""Calibration from simulated sweeps: base frames and lengths recovered, warnings, JSON round trip, and the
reconstruction of joint angles through it."""

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.human.exoskeleton.calibration import TRACKED, Calibration, calibrate, nominal_lengths
from handretarget.human.exoskeleton.reconstruct import Reconstructor, read_poses
from handretarget.human.exoskeleton.simulated import SimulatedOperator
from handretarget.human.hand_model import FINGERS, JOINT_NAMES


@pytest.fixture(scope="module")
def operator() -> SimulatedOperator:
    return SimulatedOperator(7)


def test_exact_sweeps_recover_each_base_frame_and_length(operator) -> None:
    cal = calibrate({d: operator.sweep(d, 90.0) for d in TRACKED})
    for d in TRACKED:
        f = cal.fingers[d]
        np.testing.assert_allclose(f.T_W_B, operator.T_W_B[d], atol=1e-9)  # x from the sweep's start, y its axis
        assert f.lengths.total == pytest.approx(operator.lengths[d].total, abs=1e-9)
        assert f.warnings == () and f.fit.residual_rms < 1e-9


def test_lengths_split_by_the_nominal_proportions() -> None:
    f = nominal_lengths("index", 0.1)
    assert f.total == pytest.approx(0.1) and f.d1 > f.d2 > f.d3 and f.kappa == 0.32


def test_a_short_or_rough_sweep_warns(operator) -> None:
    short = calibrate({d: operator.sweep(d, 20.0) for d in TRACKED})
    assert any("spans 20°" in w for w in short.fingers["index"].warnings)
    rough = calibrate({d: operator.sweep(d, 90.0, noise_m=0.004) for d in TRACKED})
    assert any("residual RMS" in w for w in rough.fingers["middle"].warnings)


def test_missing_or_unknown_fingers_are_refused(operator) -> None:
    with pytest.raises(InvalidInput, match=r"missing \['middle'\]"):
        calibrate({d: operator.sweep(d, 90.0) for d in ("thumb", "index")})
    with pytest.raises(InvalidInput, match=r"\['ring'\] are not tracked fingers"):
        calibrate({d: operator.sweep(d, 90.0) for d in TRACKED} | {"ring": operator.sweep("index", 90.0)})


def test_json_round_trip_keeps_what_reconstruction_needs(operator) -> None:
    cal = calibrate({d: operator.sweep(d, 90.0, noise_m=0.0005) for d in TRACKED}, operator="ada")
    back = Calibration.from_json(cal.to_json())
    assert back.operator == "ada" and back.to_json() == cal.to_json()
    with pytest.raises(InvalidInput, match="not a calibration"):
        Calibration.from_json({"fingers": {"index": {"T_W_B": [[1]]}}})


def test_reconstruction_through_an_exact_calibration_is_exact_but_for_the_coupling(operator) -> None:
    cal = calibrate({d: operator.sweep(d, 90.0) for d in TRACKED})
    # the truth's lengths split the finger unlike the nominal proportions; give the calibration the true ones
    cal = Calibration({d: type(f)(d, f.T_W_B, operator.lengths[d], f.fit) for d, f in cal.fingers.items()})
    motion = operator.motion(100)
    poses = operator.frames(motion)
    out = Reconstructor(cal).joint_angles(poses)
    assert out.reachable.all()
    for d in TRACKED:
        i = FINGERS.index(d) * 4
        # 1e-6: acos loses half the digits where a joint is nearly straight (its argument near ±1)
        np.testing.assert_allclose(out.joint_angles[:, i : i + 3], motion[d][:, :3], atol=1e-6)
    middle = FINGERS.index("middle") * 4
    for follower in ("ring", "little"):  # the untracked fingers follow the middle finger by default
        i = FINGERS.index(follower) * 4
        np.testing.assert_array_equal(out.joint_angles[:, i : i + 4], out.joint_angles[:, middle : middle + 4])
    rest = Reconstructor(cal, follow={"ring": "rest", "little": "index"}).joint_angles(poses).joint_angles
    assert (rest[:, JOINT_NAMES.index("ring_abd") : JOINT_NAMES.index("ring_dip") + 1] == 0).all()


def test_the_state_carries_poses_angles_and_keypoints(operator) -> None:
    cal = calibrate({d: operator.sweep(d, 90.0) for d in TRACKED})
    poses = np.stack([operator.tips(d, np.zeros((1, 4))) for d in TRACKED], 1)[0]  # one frame (3, 4, 4)
    state = Reconstructor(cal).state(poses)
    assert state.single and state.parts() == ("keypoints", "joint_angles", "fingertip_poses")
    assert state.p_wrist_keypoints.shape == (1, 21, 3) and state.joint_angles.shape == (1, 20)


@pytest.mark.parametrize(
    ("poses", "match"),
    [
        (np.zeros((3, 4, 4)), "not a rigid pose"),
        (np.tile(np.eye(4), (2, 4, 4)), "expected 3 fingertip poses"),
        (np.full((3, 7), np.nan), "NaN or inf"),
        (np.tile([0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0], (3, 1)), "unit norm"),
        (np.tile(np.diag([1.0, 1.0, -1.0, 1.0]), (3, 1, 1)), "not a rigid pose"),
    ],
    ids=["zeros", "shape", "nan", "quaternion_norm", "reflection"],
)
def test_bad_poses_are_refused(poses, match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        read_poses(poses)


def test_position_and_quaternion_equal_the_matrix() -> None:
    angle = 0.7
    q = [np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)]  # about z
    T, _ = read_poses(np.tile([0.01, 0.02, 0.03, *q], (3, 1)))
    c, s = np.cos(angle), np.sin(angle)
    np.testing.assert_allclose(T[0, 0, :3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(T[0, 0, :3, 3], [0.01, 0.02, 0.03])


def test_a_noisy_short_sweep_warns_that_it_does_not_fix_the_base() -> None:
    """Measured about a misplaced centre a short noisy arc can look long; the fit's own σ of the base tells."""
    warned = 0
    for seed in range(10):
        op = SimulatedOperator(seed)
        f = calibrate({d: op.sweep(d, 20.0, noise_m=0.0005) for d in TRACKED}).fingers["index"]
        warned += any("fixes the base only to" in w for w in f.warnings)
    assert warned == 10
    op = SimulatedOperator(0)
    good = calibrate({d: op.sweep(d, 90.0, noise_m=0.0005) for d in TRACKED}).fingers["index"]
    assert good.warnings == () and good.fit.base_std_m < 0.002
    assert np.linalg.norm(good.T_W_B[:3, 3] - op.T_W_B["index"][:3, 3]) < 0.003


def test_a_sweep_that_extends_is_warned_about(operator) -> None:
    backwards = {d: operator.sweep(d, 90.0)[::-1] for d in TRACKED}  # from bent to straight: an extension
    f = calibrate(backwards).fingers["index"]
    assert any("toward the back of the hand" in w for w in f.warnings)
    long = {d: operator.sweep(d, 270.0) for d in TRACKED}  # past half a turn: still read as flexion
    np.testing.assert_allclose(calibrate(long).fingers["index"].T_W_B, operator.T_W_B["index"], atol=1e-9)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda j: j["fingers"].pop("middle"), r"fingers \['middle'\] missing"),
        (lambda j: j.update(fingers=[1, 2, 3]), "not a calibration"),
        (lambda j: j["fingers"]["index"].update(phalanges_m=[0.04, float("nan"), 0.02]), "positive lengths"),
        (lambda j: j["fingers"]["index"].update(phalanges_m=[0.04, 0.0, 0.02]), "positive lengths"),
        (lambda j: j["fingers"]["index"].update(T_W_B=np.diag([2.0, 1.0, 1.0, 1.0]).tolist()), "rigid transform"),
        (lambda j: j["fingers"]["index"].update(T_W_B=np.zeros((4, 4)).tolist()), "rigid transform"),
    ],
    ids=["missing_finger", "fingers_list", "nan_phalanx", "zero_phalanx", "scaled", "singular"],
)
def test_a_bad_calibration_file_is_refused(operator, edit, match: str) -> None:
    data = calibrate({d: operator.sweep(d, 90.0) for d in TRACKED}).to_json()
    edit(data)
    with pytest.raises(InvalidInput, match=match):
        Calibration.from_json(data)
