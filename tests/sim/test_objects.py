"""The grasp suite's objects: sizes and masses as specified, and each one rests still on the table."""

import numpy as np
import pybullet as pb
import pytest

from handretarget.errors import InvalidInput
from handretarget.sim.contacts import contacts_between
from handretarget.sim.objects import OBJECTS, object_spec, spawn_object


@pytest.fixture
def table():
    client = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    plane = pb.createMultiBody(
        0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client), physicsClientId=client
    )
    yield client, plane
    pb.disconnect(client)


def test_the_eight_objects_of_the_paper():
    assert set(OBJECTS) == {
        "apple", "peach", "building_block", "computer_mouse", "plush_toy", "banana", "water_bottle", "tissue",
    }  # fmt: skip
    assert OBJECTS["apple"].grasp_width == pytest.approx(0.075)
    assert OBJECTS["building_block"].grasp_width == pytest.approx(0.04)
    assert OBJECTS["tissue"].mass < 0.005 and OBJECTS["water_bottle"].mass < 0.05


def test_unknown_object_names_the_known_ones():
    with pytest.raises(InvalidInput, match="apple"):
        object_spec("pear")


@pytest.mark.parametrize("name", sorted(OBJECTS))
def test_object_rests_on_the_table(table, name):
    client, plane = table
    spec = OBJECTS[name]
    body = spawn_object(client, spec, (0.01, -0.02), 0.3)
    assert pb.getDynamicsInfo(body, -1, physicsClientId=client)[0] == pytest.approx(spec.mass)
    p0 = np.array(pb.getBasePositionAndOrientation(body, physicsClientId=client)[0])
    for _ in range(240):
        pb.stepSimulation(physicsClientId=client)
    p1 = np.array(pb.getBasePositionAndOrientation(body, physicsClientId=client)[0])
    assert np.linalg.norm(p1 - p0) < 3e-3  # the soft plush sinks ~2 mm into the table
    lo, hi = pb.getAABB(body, physicsClientId=client)
    assert lo[2] < 2e-3  # on the table, not floating
    if name not in ("tissue",):  # the sheet stands in its box, held by the slot, not the table
        forces = sum(c.normal_force for c in contacts_between(client, body, plane, {}))
        assert forces == pytest.approx(spec.mass * 9.81, rel=0.05)


def test_mass_sits_at_the_shapes_centre_not_at_the_footprint(table):
    """PyBullet puts a body's centre of mass at its origin unless told: here the origin is on the table."""
    client, _ = table
    for name in ("apple", "water_bottle", "banana"):
        spec = OBJECTS[name]
        body = spawn_object(client, spec, (0.0, 0.0), 0.0)
        local_com = np.array(pb.getDynamicsInfo(body, -1, physicsClientId=client)[3])
        lo, hi = pb.getAABB(body, physicsClientId=client)
        assert local_com[2] == pytest.approx((lo[2] + hi[2]) / 2, abs=0.02 if name == "water_bottle" else 1e-3)
