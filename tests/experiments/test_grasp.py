"""The grasp suite: planning from the robot's closing geometry, one trial per task type, the table."""

import numpy as np
import pytest

from handretarget.cli.main import main
from handretarget.errors import InvalidInput
from handretarget.experiments.grasp import (
    PALM_FACE_X,
    TABLE_CLEARANCE_M,
    TASKS,
    GraspSuite,
    TrialResult,
    object_spec,
    summarise,
    task_of,
)
from handretarget.human.grasp_demo import synergy
from handretarget.human.hand_model import HandShape, HumanHandModel
from handretarget.sim.hand import SimHand, _mesh_pad
from handretarget.sim.objects import OBJECTS, ObjectSpec, Part
from tests.conftest import shared_path


@pytest.fixture(scope="module")
def suite():
    return GraspSuite.load()


def _sphere(width: float) -> ObjectSpec:
    return ObjectSpec(f"sphere_{width}", (Part("sphere", (width / 2,), (0, 0, width / 2)),), 0.1, width, width / 2)


@pytest.mark.parametrize("grasp", [t.grasp for t in TASKS])
def test_smaller_objects_are_grasped_tighter_and_never_inside_the_palm(suite, grasp):
    plans = [suite.plan(grasp, _sphere(w)) for w in (0.09, 0.07, 0.05)]
    closures = [c for c, _, _ in plans]
    assert closures[0] <= closures[1] <= closures[2] and closures[0] < closures[2]
    for w, (_, p, _) in zip((0.09, 0.07, 0.05), plans, strict=True):
        assert p[0] - w / 2 >= PALM_FACE_X  # the object's top stays below the palm's face
        # no pad has reached the table when they touch the object (its bottom is at p_x + w/2: x is "down")
        k = suite._closing(grasp)
        touch = np.nonzero(k.gap <= w)[0][0]
        assert k.reach[touch] + TABLE_CLEARANCE_M <= p[0] + w / 2 + 1e-9


def test_oblong_objects_are_turned_onto_the_grasp_axis(suite):
    """The tissue's thin axis (its y) ends along the line from the thumb's pad to the index pad."""
    spec = object_spec("tissue")
    _, _, yaw = suite.plan("pinch", spec)
    k = suite._closing("pinch")
    touch = int(np.nonzero(k.gap <= spec.grasp_width)[0][0]) if (k.gap <= spec.grasp_width).any() else -1
    a_world = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]) @ k.axis[touch]  # palm down
    thin_axis = np.array([-np.sin(yaw), np.cos(yaw)])
    horizontal = a_world[:2] / np.linalg.norm(a_world[:2])
    assert abs(thin_axis @ horizontal) == pytest.approx(1.0)


@pytest.mark.parametrize("grasp", [t.grasp for t in TASKS])
def test_the_aperture_is_to_the_finger_the_thumb_closes_onto(suite, grasp):
    """At every closure the gap is the thumb pad's to the nearest working pad, measured here afresh from the
    closing's joint angles; in the power grasp the robot's thumb sweeps across the palm onto the index."""
    k = suite._closing(grasp)
    working = {"power": 3, "tripod": 2, "pinch": 1}[grasp]  # index, middle, ring in that order
    model = HumanHandModel(HandShape(hand_length=0.18))
    q = suite.r.retarget_batch(model.keypoints(synergy(grasp, model, k.closure)), frame="wrist").qpos
    names = ["thumb", *("index", "middle", "ring")[:working]]
    links = [suite._tips[f"wrist_{f}"] for f in names]
    with SimHand(suite._urdf, suite.r.joint_names) as kin:
        pads = [kin.pad(link) for link in links]
        for i in (0, len(q) // 2, len(q) - 1):
            kin.reset(q[i])
            p = np.array([kin.link_position(link, c) for link, (c, _) in zip(links, pads, strict=True)])
            gaps = np.linalg.norm(p[1:] - p[0], axis=-1) - pads[0][1] - np.array([r for _, r in pads[1:]])
            assert k.gap[i] == pytest.approx(gaps.min(), abs=1e-6)
            assert k.opposed[i] == names[1 + gaps.argmin()]
            np.testing.assert_allclose(k.middle[i], 0.5 * (p[0] + p[1 + gaps.argmin()]), atol=1e-6)
    if grasp == "power":
        touch = int(np.nonzero(k.gap <= object_spec("apple").grasp_width)[0][0])
        assert k.opposed[touch] == "index"


@pytest.mark.parametrize(("name", "seed"), [("apple", 2), ("plush_toy", 0), ("water_bottle", 2)])  # one per task
def test_one_trial_per_task_type(suite, name, seed):
    r = suite.run_trial(name, seed)
    assert r.task == task_of(name).name and r.object == name
    assert r.success, r  # these seeds lift their object in the README's table
    assert r.final_lift_m >= 0.05 and r.hold_contacts > 0 and r.hold_force_n > 0
    assert 2.0 < r.time_s < 5.0  # reach, close, settle and part of the lift
    again = suite.run_trial(name, seed)
    assert again == r  # seeded: the same trial twice


def test_unknown_object(suite):
    with pytest.raises(InvalidInput, match="apple"):
        suite.run_trial("pear", 0)


def test_rows_count_successes_and_average_their_times():
    results = [
        TrialResult("four-finger grasp", "apple", 0, True, 2.0, 0.1, 3, 5.0),
        TrialResult("four-finger grasp", "apple", 1, False, None, 0.0, 0, 0.0),
        TrialResult("four-finger grasp", "apple", 2, True, 3.0, 0.1, 3, 5.0),
        TrialResult("two-finger pinch", "tissue", 0, False, 2.5, 0.06, 1, 1.0),  # reached 5 cm, then fell
    ]
    rows = summarise(results)
    assert [r.object for r in rows] == ["apple", "tissue"]  # Table 3's order
    assert rows[0].successes == 2 and rows[0].success_pct == pytest.approx(200 / 3)
    assert rows[0].mean_time_s == pytest.approx(2.5) and rows[1].mean_time_s is None
    assert rows[0].fingers == 4 and rows[1].paper_success_pct == 60
    assert set(OBJECTS) == {o for t in TASKS for o in t.objects}


def test_experiments_command(capsys):
    assert main(["experiments", "grasp", "--trials", "1", "--objects", "plush_toy"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith("| task |") and len(out) == 3
    assert "plush toy" in out[2] and "(1/1)" in out[2]
    assert main(["experiments", "grasp", "--objects", "pear"]) == 2


REFERENCE_ALLEGRO = shared_path("reference", "allegro_hand", "allegro_hand_right.urdf")


@pytest.fixture(scope="module")
def reference_suite():
    if not REFERENCE_ALLEGRO.is_file():
        pytest.skip(f"reference Allegro absent: {REFERENCE_ALLEGRO}")
    return GraspSuite.load(urdf=REFERENCE_ALLEGRO)


def test_another_urdf_of_the_hand_replaces_the_generated_one(suite, reference_suite):
    assert reference_suite._urdf == REFERENCE_ALLEGRO.resolve() and suite._urdf.name == "allegro_hand_right.urdf"
    assert suite._urdf.parent.name == "urdf"  # the default stays the project's generated URDF
    with SimHand(reference_suite._urdf, reference_suite.r.joint_names) as kin:
        centre, radius = kin.pad("link_3.0_tip")  # a mesh tip: its rounded end, 12 mm as the generated sphere
    np.testing.assert_allclose(centre, [0.0, 0.0, -0.012], atol=2e-4)
    assert radius == pytest.approx(0.012, abs=2e-4)
    # the same kinematics: the plans agree within a millimetre
    for grasp in ("power", "pinch"):
        (c_gen, p_gen, _), (c_ref, p_ref, _) = (s.plan(grasp, _sphere(0.07)) for s in (suite, reference_suite))
        assert abs(c_gen - c_ref) < 0.03 and np.abs(p_gen - p_ref).max() < 1e-3


def test_a_trial_on_the_reference_meshes(reference_suite):
    r = reference_suite.run_trial("plush_toy", 0)
    assert r.success and r.hold_contacts > 0, r


def test_experiments_command_with_another_urdf(capsys, tmp_path):
    if not REFERENCE_ALLEGRO.is_file():
        pytest.skip(f"reference Allegro absent: {REFERENCE_ALLEGRO}")
    assert main(["experiments", "grasp", "--trials", "1", "--objects", "water_bottle", "--urdf",
                 str(REFERENCE_ALLEGRO)]) == 0  # fmt: skip
    out = capsys.readouterr().out.strip().splitlines()
    assert "water bottle" in out[2] and "(1/1)" in out[2]
    assert main(["experiments", "grasp", "--objects", "apple", "--urdf", str(tmp_path / "none.urdf")]) == 2
    assert "none.urdf" in capsys.readouterr().err


def test_mesh_pad_is_the_rounded_end_of_the_tip():
    """A capsule-like tip mesh along z, ending at its link origin: the sphere its end rounds into."""
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.stack([0.01 * np.cos(a), 0.01 * np.sin(a)], -1)
    cap = [np.append(0.01 * np.sin(t) * np.array([np.cos(b), np.sin(b)]), -0.01 + 0.01 * np.cos(t))
           for t in np.linspace(0, np.pi / 2, 6) for b in a]  # fmt: skip
    p_link = np.vstack([np.hstack([ring, np.full((24, 1), z)]) for z in (-0.03, -0.02, -0.01)] + [np.array(cap)])
    centre, radius = _mesh_pad(p_link)
    np.testing.assert_allclose(centre, [0.0, 0.0, -0.01], atol=1e-9)
    assert radius == pytest.approx(0.01)
    centre, radius = _mesh_pad(p_link[:, [2, 0, 1]] * [-1, 1, 1])  # the same tip pointing along −x
    np.testing.assert_allclose(centre, [0.01, 0.0, 0.0], atol=1e-9)
