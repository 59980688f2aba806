"""The link pairs always in contact, as init-config samples them (``handretarget.sim.touching``)."""

from __future__ import annotations

from handretarget.robot.hand_structure import read_hand
from handretarget.sim.touching import always_touching
from tests.hands import HandSpec, hand_urdf


def _pairs(tmp_path, spec: HandSpec, seed: int = 0) -> list[tuple[str, str]]:
    urdf = hand_urdf(tmp_path / "hand.urdf", spec)
    hand = read_hand(urdf)
    return always_touching(urdf, hand.joint_names, hand.held, seed=seed)


def test_a_link_overlapping_the_palm_at_rest_is_found_and_nothing_else(tmp_path) -> None:
    assert _pairs(tmp_path, HandSpec()) == []
    found = _pairs(tmp_path, HandSpec(thumb_overlaps_palm=True))
    assert found == [("palm", "thumb_mcp_link")]
    assert _pairs(tmp_path, HandSpec(thumb_overlaps_palm=True), seed=1) == found  # not a matter of the draw

