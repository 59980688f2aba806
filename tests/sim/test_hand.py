"""The simulated hand: PyBullet's own reason when it refuses a URDF, link pairs to ignore, held joints fixed."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
from pydantic import ValidationError

from handretarget.errors import ConfigError
from handretarget.retarget.mappers import load_mapper_config
from handretarget.sim.hand import SimHand
from handretarget.sim.params import SimParams

ALLEGRO = Path(__file__).resolve().parents[2] / "urdf" / "allegro_hand_right.urdf"
ALLEGRO_JOINTS = [f"joint_{i}.0" for i in range(16)]


@pytest.fixture
def overlapping(urdf_writer):
    """A palm with a thumb and a finger, each on its own joint and each box overlapping the palm's at rest."""
    w = urdf_writer
    return w.write(
        w.link("palm", collision=w.box((0.08, 0.02, 0.08))),
        w.link("thumb_base"),
        w.link("thumb", collision=w.box((0.02, 0.02, 0.02))),
        w.link("finger_base"),
        w.link("finger", collision=w.box((0.02, 0.02, 0.02))),
        w.joint("thumb_yaw", "palm", "thumb_base", xyz=(0.03, 0.0, 0.0)),
        w.joint("thumb_pitch", "thumb_base", "thumb", axis=(1, 0, 0)),
        w.joint("finger_yaw", "palm", "finger_base", xyz=(-0.03, 0.0, 0.04)),
        w.joint("finger_pitch", "finger_base", "finger", axis=(1, 0, 0)),
    )


JOINTS = ["thumb_yaw", "thumb_pitch", "finger_yaw", "finger_pitch"]


def test_pybullets_own_reason_is_in_the_error(urdf_writer):
    w = urdf_writer
    path = w.write(w.link("palm", collision=w.box()), w.link("finger"), w.joint("knuckle", "wrist", "finger"))
    with pytest.raises(ConfigError, match="PyBullet could not load it: Cannot find parent link for a joint knuckle"):
        SimHand(path, ["knuckle"])


def test_an_ignored_pair_is_not_reported_and_other_overlaps_are(overlapping):
    with SimHand(overlapping, JOINTS) as hand:
        hand.reset(np.zeros(4))
        every = {(c.link_a, c.link_b): c.depth for c in hand.self_collisions()}
    assert sorted(every) == [("palm", "finger"), ("palm", "thumb")]
    assert every[("palm", "thumb")] == pytest.approx(0.02)  # the thumb's box 1 cm in from each side of the palm
    params = SimParams(ignore_collisions=[("thumb", "palm")])  # either order
    with SimHand(overlapping, JOINTS, params) as hand:
        hand.reset(np.zeros(4))
        assert [(c.link_a, c.link_b) for c in hand.self_collisions()] == [("palm", "finger")]
        hand.drive(np.zeros(4), 4)
        touching = pb.getContactPoints(hand.body, hand.body, physicsClientId=hand.client)
        pushed = {frozenset((hand.link_names[c[3]], hand.link_names[c[4]])) for c in touching}
    assert pushed == {frozenset(("palm", "finger"))}  # the ignored pair does not push apart in the physics either


def test_ignore_collisions_names_two_links_the_hand_has(overlapping):
    with pytest.raises(ConfigError, match=r"sim.ignore_collisions: links \['thumbb'\] are not in .* \('thumbb': close "
                       r"are \['thumb', 'thumb_base'\]\); its links: \['finger', "):  # fmt: skip
        SimHand(overlapping, JOINTS, SimParams(ignore_collisions=[("palm", "thumbb")]))
    with pytest.raises(ValidationError, match=r"\['palm'\] paired with itself"):
        SimParams(ignore_collisions=[("palm", "palm")])


def test_a_held_allegro_joint_leaves_every_other_link_where_it_was():
    """Index abduction held: a fixed joint in the physics, and every link where the full hand puts it with that
    joint at 0; the other joints keep their PyBullet indices."""
    rng = np.random.default_rng(0)
    driven = ALLEGRO_JOINTS[1:]
    with SimHand(ALLEGRO, ALLEGRO_JOINTS) as full, SimHand(ALLEGRO, driven, held=["joint_0.0"]) as held:
        assert held.link_names == full.link_names and held.joint_index == full.joint_index[1:]
        assert pb.getJointInfo(held.body, full.joint_index[0], physicsClientId=held.client)[2] == pb.JOINT_FIXED
        for _ in range(5):
            q = rng.uniform(-0.3, 1.2, 16)
            q[0] = 0.0
            full.reset(q)
            held.reset(q[1:])
            for name in full.link_names.values():
                assert np.allclose(held.link_position(name), full.link_position(name), atol=1e-9), name


def test_from_config_brings_the_held_joints_and_the_sim_settings():
    config = load_mapper_config("allegro_right")
    config = config.model_copy(update={
        "joint_names": config.joint_names[1:], "held": ("joint_0.0",),
        "sim": SimParams(collision_margin=0.002, ignore_collisions=[("link_1.0", "link_5.0")]),
    })  # fmt: skip
    with SimHand.from_config(config) as hand:
        assert hand.params is config.sim and hand.joint_names == list(config.joint_names)
        assert pb.getJointInfo(hand.body, 0, physicsClientId=hand.client)[2] == pb.JOINT_FIXED
        names = {frozenset((hand.link_names[a], hand.link_names[b])) for a, b in hand.pairs}
    assert frozenset(("link_1.0", "link_5.0")) not in names and frozenset(("link_2.0", "link_6.0")) in names


def test_pybullets_printing_goes_to_stderr_not_stdout(urdf_writer, capfd, caplog):
    """A link without <inertial> makes PyBullet print from C; none of it may reach stdout (the CLI's JSON), and
    its warning, a line per link, gives way to SimHand's one, which says the mass given instead."""
    w = urdf_writer
    path = w.write(w.link("palm", collision=w.box()), w.link("tip", mass=None), w.joint("j", "palm", "tip"))
    with caplog.at_level(logging.WARNING, logger="handretarget.sim.hand"), SimHand(path, ["j"]):
        pass
    out, err = capfd.readouterr()
    assert out == "" and "No inertial data for link" not in err
    assert "1 link(s) without <inertial> (tip): given 0.03 kg each" in caplog.text


def test_unquoted_numeric_link_names_in_ignore_collisions_are_read_as_names():
    """YAML reads `[[0, palm]]` with a number; the link is named "0", as joint_names' numbers are names."""
    from handretarget.sim.params import SimParams

    pairs = SimParams.model_validate({"ignore_collisions": [[0, "palm"], ["tip", 12]]}).ignore_collisions
    assert pairs == (("0", "palm"), ("tip", "12"))
