"""Virtual contact forces, the grasp wrench residuals, and the contact velocities and friction they read."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from handretarget.sim.contacts import Contact, contacts_between
from handretarget.sim.grasp_check import check_grasp, virtual_force
from handretarget.sim.params import GraspCheckParams

NO_FRICTION = GraspCheckParams(friction=False)


def contact(p, n, depth=1e-3, v=0.0, friction=None) -> Contact:
    return Contact("tip", np.array(p, float), np.array(n, float), depth, 0.0, v, friction)


def test_virtual_force_is_spring_damper_along_the_normal_and_never_pulls() -> None:
    p = GraspCheckParams(k_p=1000.0, k_d=10.0)
    np.testing.assert_allclose(virtual_force(contact([0, 0, 0], [1, 0, 0], 2e-3, -0.1), p), [-(2.0 + 1.0), 0, 0])
    np.testing.assert_allclose(virtual_force(contact([0, 0, 0], [1, 0, 0], 1e-3, 0.5), p), [0, 0, 0])  # separating


def test_opposed_pinch_balances_and_an_offset_one_turns() -> None:
    pinch = [contact([0.02, 0, 0], [1, 0, 0]), contact([-0.02, 0, 0], [-1, 0, 0])]
    ok = check_grasp(pinch, np.zeros(3), NO_FRICTION)
    assert ok.stable and ok.force_residual < 1e-12 and ok.moment_residual < 1e-12
    skew = [contact([0.02, 0.01, 0], [1, 0, 0]), contact([-0.02, -0.01, 0], [-1, 0, 0])]
    turned = check_grasp(skew, np.zeros(3), NO_FRICTION)
    assert turned.force_residual < 1e-12
    assert turned.moment_residual == pytest.approx(2 * 0.01 * 2.0)  # two 2 N forces 1 cm off the centre
    assert not turned.stable  # 0.04 N·m > 0.02


def test_weight_needs_friction_to_be_held() -> None:
    pinch = [contact([0.02, 0, 0], [1, 0, 0]), contact([-0.02, 0, 0], [-1, 0, 0])]
    weight = check_grasp(pinch, np.zeros(3), NO_FRICTION, mass_kg=0.1)
    assert weight.force_residual == pytest.approx(0.981) and not weight.stable
    up_on_object = np.array([0, 0, 0.4905])  # the solver reports friction on the hand: the object gets −f
    held = [contact(c.p_world, c.normal_world, friction=-up_on_object) for c in pinch]
    assert check_grasp(held, np.zeros(3), GraspCheckParams(), mass_kg=0.1).force_residual < 1e-9
    assert not check_grasp([], np.zeros(3), GraspCheckParams()).stable  # nothing touches: never stable


@pytest.fixture
def world():
    client = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    yield client
    pb.disconnect(client)


def _box(client, z: float, tilt: float = 0.0) -> tuple[int, int]:
    """A tilted fixed slab (the 'hand') and a 0.2 kg box above it."""
    slab = pb.createMultiBody(
        0, pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.5, 0.5, 0.01], physicsClientId=client),
        basePosition=[0, 0, -0.01], baseOrientation=pb.getQuaternionFromEuler([tilt, 0, 0]), physicsClientId=client,
    )  # fmt: skip
    box = pb.createMultiBody(
        0.2, pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.02] * 3, physicsClientId=client),
        basePosition=[0, 0, z], baseOrientation=pb.getQuaternionFromEuler([tilt, 0, 0]), physicsClientId=client,
    )  # fmt: skip
    pb.changeDynamics(box, -1, lateralFriction=1.0, physicsClientId=client)
    pb.changeDynamics(slab, -1, lateralFriction=1.0, physicsClientId=client)
    return slab, box


def test_contact_reports_the_approach_velocity(world) -> None:
    slab, box = _box(world, 0.0199)  # 0.1 mm into the slab
    pb.resetBaseVelocity(box, [0, 0, -0.5], physicsClientId=world)
    pb.performCollisionDetection(physicsClientId=world)
    found = contacts_between(world, box, slab, {-1: "box"})
    assert found and all(c.normal_velocity == pytest.approx(-0.5, abs=1e-9) for c in found)


def test_friction_holds_a_box_on_a_slope(world) -> None:
    tilt = 0.3  # rad; tan 0.3 < μ = 1: the box stays
    slab, box = _box(world, 0.0201 / np.cos(tilt), tilt)
    for _ in range(240):
        pb.stepSimulation(physicsClientId=world)
    found = contacts_between(world, box, slab, {-1: "box"})  # the box plays the hand: friction on it holds it
    friction = sum(c.friction_world for c in found)
    normal = sum(c.normal_force * c.normal_world for c in found)
    np.testing.assert_allclose(friction + normal, [0, 0, 0.2 * 9.81], atol=0.02)  # they carry its weight
    assert friction[1] > 0  # uphill (+y, +z on this slope), against the pull of gravity
    assert np.linalg.norm(friction) == pytest.approx(0.2 * 9.81 * np.sin(tilt), rel=0.05)
