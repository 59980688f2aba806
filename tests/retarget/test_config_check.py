"""``check_config``: every trap a new vector config falls into gives its finding, and only that one — built from
the project's own Allegro URDF and config, broken one way each in tmp_path; the shipped Allegro configs give
none."""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from handretarget.cli.main import main
from handretarget.config import MODELS_DIR, read_config
from handretarget.errors import ConfigError
from handretarget.retarget.config_check import check_config, read_vector_config, retarget_fist
from handretarget.retarget.mappers import load_mapper_config
from tests.conftest import shipped_configs

URDF = MODELS_DIR.parent / "urdf" / "allegro_hand_right.urdf"


def _write(tmp_path: Path, edit=None, **fields) -> Path:
    """The right Allegro's URDF (``edit(root)`` applied) and config (``fields`` replaced) in tmp_path."""
    tree = ET.parse(URDF)
    if edit is not None:
        edit(tree.getroot())
    tree.write(tmp_path / "hand.urdf")
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text()) | {"urdf": "hand.urdf"} | fields
    path = tmp_path / "hand.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def _check(path):
    report = check_config(read_vector_config(path))
    return report, [f.kind for f in report.findings]


def _link(root: ET.Element, name: str) -> ET.Element:
    return next(e for e in root.findall("link") if e.attrib["name"] == name)


def _vectors(**links) -> list[dict]:
    """The shipped vectors, those named in ``links`` pointed at other robot links."""
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())["vectors"]
    return [v | ({"links": links[v["name"]]} if v["name"] in links else {}) for v in raw]


SHIPPED = [n for n in shipped_configs() if read_config(n)[1].get("mapper", "vector") == "vector"]


@pytest.mark.parametrize("name", SHIPPED)
def test_the_shipped_vector_configs_give_no_warnings(name) -> None:
    report, kinds = _check(name)
    assert kinds == [] and report.load_error is None
    angles = report.frames["angles_deg"]
    assert max(a for f, a in angles.items() if f != "thumb") < 10.0 and report.frames["across_deg"] < 10.0
    assert len(report.tips) >= 4 and all(t["short_mm"] == 0.0 for t in report.tips.values())
    assert report.joints["unused"] == []
    fist = retarget_fist(report)
    assert fist["converged"] and report.findings == []
    skeleton = report.skeleton
    rows = [skeleton.points.index(p) for p in skeleton.tips]
    reach = [np.linalg.norm(skeleton.p_wrist_points(q)[rows], axis=1).mean() for q in (skeleton.q_zero(), fist["q"])]
    assert reach[1] < 0.75 * reach[0]  # the fingertips come in toward the wrist: a fist


def test_the_allegro_configs_are_among_them() -> None:
    assert {"allegro_right", "allegro_left"} <= set(SHIPPED)


@pytest.mark.parametrize(
    "rpy, turned",
    [((math.pi / 2, 0.0, 0.0), "fingers"), ((0.0, 0.0, math.pi / 2), "across")],  # roll; yaw, about the fingers
)
def test_a_wrist_frame_turned_90_degrees_is_found_and_the_right_one_suggested(tmp_path, caplog, rpy, turned) -> None:
    report, kinds = _check(_write(tmp_path, R_robot_human_rpy=list(rpy)))
    assert kinds == ["frames"]
    angles = report.frames["angles_deg"]
    fingers = [angles[f] for f in ("index", "middle", "ring")]
    if turned == "fingers":
        assert min(fingers) > 80.0
    else:  # a turn about the fingers leaves them where they were: only the direction across them tells
        assert max(fingers) < 25.0 and report.frames["across_deg"] > 80.0
    np.testing.assert_allclose(report.frames["suggested_R_robot_human_rpy"], [0.0, 0.0, 0.0], atol=0.1)
    assert "R_robot_human_rpy" in report.findings[0].fix
    with caplog.at_level(logging.WARNING):
        assert retarget_fist(report) is not None
    assert [r.name for r in caplog.records] == []  # the Retargeter's own frame warning: the finding says it once


def test_a_link_without_inertial_is_named_with_the_mass_the_check_gives_it(tmp_path) -> None:
    def drop_inertial(root):
        link = _link(root, "link_3.0")
        link.remove(link.find("inertial"))

    report, kinds = _check(_write(tmp_path, drop_inertial))
    assert kinds == ["inertial"] and report.links_without_inertial == ["link_3.0"]
    assert "0.03 kg" in report.findings[0].message
    report, _ = _check(_write(tmp_path, drop_inertial, sim={"missing_link_mass": 0.05}))
    assert "0.05 kg" in report.findings[0].message


def test_a_movable_joint_nobody_drives_is_a_warning_where_the_loader_refuses(tmp_path) -> None:
    names = [f"joint_{i}.0" for i in range(15)]
    path = _write(tmp_path, joint_names=names)
    with pytest.raises(ConfigError, match="joint_15.0"):
        load_mapper_config(path)
    report, kinds = _check(path)
    assert kinds == ["joints"] and report.joints["unused"] == ["joint_15.0"]
    assert "'joint_15.0'" in report.findings[0].message and "held:" in report.findings[0].fix
    assert "neither in joint_names nor held" in report.load_error
    fist = retarget_fist(report)  # it still retargets, joint 15 standing at 0
    assert fist["q"].shape == (15,) and kinds == [f.kind for f in report.findings]
    report, kinds = _check(_write(tmp_path, joint_names=names, held=["joint_15.0"]))
    assert kinds == [] and report.joints["held"] == ["joint_15.0"] and report.load_error is None


def test_a_fingertip_vector_at_the_link_before_the_tip_is_found(tmp_path) -> None:
    report, kinds = _check(_write(tmp_path, vectors=_vectors(wrist_index=["wrist", "link_3.0"])))
    assert kinds == ["tips"]
    tip = report.tips["link_3.0"]
    assert tip["chain_end"] == "link_3.0_tip" and tip["vectors"] == ["wrist_index"]
    assert 35.0 < tip["short_mm"] < 39.0  # the distal link's 38.7 mm, nearly along the straight finger
    assert "a link below it" in report.findings[0].message and "'link_3.0_tip'" in report.findings[0].fix


def test_a_fingertip_point_short_of_the_end_of_its_own_link_is_found(tmp_path) -> None:
    report, kinds = _check(_write(tmp_path, vectors=_vectors(wrist_index=["wrist", "link_3.0_tip@0,0,-0.02"])))
    assert kinds == ["tips"] and report.tips["link_3.0_tip@0,0,-0.02"]["short_mm"] == pytest.approx(20.0, abs=1.0)
    assert "on its chain" in report.findings[0].message


def test_a_missing_mesh_is_named(tmp_path) -> None:
    def add_mesh(root):
        visual = ET.SubElement(_link(root, "link_3.0"), "visual")
        ET.SubElement(ET.SubElement(visual, "geometry"), "mesh", filename="meshes/no_such.stl")

    report, kinds = _check(_write(tmp_path, add_mesh))
    assert kinds == ["meshes"] and report.missing_meshes == ["meshes/no_such.stl"]
    assert str(tmp_path) in report.findings[0].message


def _mimic(root):
    joint = next(e for e in root.findall("joint") if e.attrib["name"] == "joint_3.0")
    ET.SubElement(joint, "mimic", joint="joint_2.0", multiplier="0.8", offset="0.1")


def test_a_mimic_joint_that_follows_a_driven_one_is_reported_not_warned(tmp_path) -> None:
    names = [f"joint_{i}.0" for i in range(16) if i != 3]
    report, kinds = _check(_write(tmp_path, _mimic, joint_names=names))
    assert kinds == [] and report.joints["follow"] == {"joint_3.0": "follows joint_2.0 ×0.8 + 0.1"}
    assert report.joints["unused"] == []
    report, kinds = _check(_write(tmp_path, _mimic))
    assert kinds == ["joints"] and "joint_names: ['joint_3.0'] are mimic joints" in report.findings[0].message
    assert retarget_fist(report) is None  # the retargeter refuses to drive a mimic joint
    names = [f"joint_{i}.0" for i in range(16) if i not in (2, 3)]
    report, kinds = _check(_write(tmp_path, _mimic, joint_names=names, held=["joint_2.0"]))
    assert kinds == ["joints"] and "mimic joints ['joint_3.0'] follow no joint" in report.findings[0].message


def test_names_the_urdf_lacks_are_findings_and_the_fist_is_skipped(tmp_path) -> None:
    report, kinds = _check(_write(tmp_path, vectors=_vectors(wrist_index=["wrist", "link_3.0_tpi"])))
    assert kinds == ["links"] and "link_3.0_tip" in report.findings[0].fix
    assert retarget_fist(report) is None and [f.kind for f in report.findings] == ["links", "fist"]
    report, kinds = _check(_write(tmp_path, joint_names=[*(f"joint_{i}.0" for i in range(16)), "joint_99"]))
    assert "joints" in kinds and "['joint_99']" in report.findings[0].message


def test_what_cannot_be_checked_is_refused_by_name(tmp_path) -> None:
    with pytest.raises(ConfigError, match="unknown robot config"):
        read_vector_config(tmp_path / "none.yaml")
    with pytest.raises(ConfigError, match="checks 'vector' configs"):
        read_vector_config("allegro_right_joint")
    with pytest.raises(ConfigError, match="no such URDF"):
        read_vector_config(_write(tmp_path, urdf="gone.urdf"))
    path = _write(tmp_path)
    (tmp_path / "hand.urdf").write_text("<robot><link name='a'>")
    with pytest.raises(ConfigError, match="could not be read"):
        check_config(read_vector_config(path))
    with pytest.raises(ConfigError, match="wrist_link: 'wirst'"):
        check_config(read_vector_config(_write(tmp_path, wrist_link="wirst")))


def test_a_finger_left_out_or_followed_by_the_wrong_human_finger_is_a_finding(tmp_path) -> None:
    """What the count-based init-config wrote for the Schunk SVH: the ring chain (one driven joint) in no vector,
    the human ring on the little chain, the human little on none; and, on a partly mimic finger, PIP and DIP
    points one knuckle too close to the palm."""
    from tests.hands import FINGER_BASES, Finger, HandSpec, hand_urdf

    five = ("thumb", *FINGER_BASES)
    kinds = {"ring": ("none", "driven", "mimic", "mimic"), "index": ("driven", "driven", "driven", "mimic")}
    fingers = tuple(Finger(n, kinds.get(n, ("driven",) * 4)) for n in five)
    urdf = hand_urdf(tmp_path / "hand.urdf", HandSpec(fingers=fingers))
    assert main(["init-config", str(urdf), "-o", str(tmp_path / "good.yaml")]) == 0
    good = yaml.safe_load((tmp_path / "good.yaml").read_text())
    assert _check(tmp_path / "good.yaml")[1] == []
    wrong = {"wrist_ring": ["root", "little_tip"], "wrist_index_pip": ["root", "index_mcp_link"]}
    vectors = [v | {"links": wrong[v["name"]]} if v["name"] in wrong else v for v in good["vectors"]
               if "little" not in v["name"] and "ring" not in v["name"] or v["name"] == "wrist_ring"]  # fmt: skip
    raw = {k: v for k, v in good.items() if k != "keep_apart"} | {"vectors": vectors}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(raw))
    report, kinds = _check(tmp_path / "bad.yaml")
    messages = [f.message for f in report.findings]
    assert kinds == ["fingers"] * 4, messages
    assert "the robot finger ending at 'ring_tip'" in messages[0] and "in no vector" in messages[0]
    assert "the human ring drives the robot finger ending at 'little_tip', which by its place" in messages[1]
    assert "'index_mcp_link', 45 mm from the knuckle 'index_pip_link'" in messages[2]
    assert "the human little drives no robot finger" in messages[3]
    assert report.fingers["ring_tip"] == {"human": "ring", "joints": ["ring_mcp", "ring_pip", "ring_dip"],
                                          "in_vectors": False}  # fmt: skip


def test_two_robot_fingers_following_one_human_finger_is_a_finding(tmp_path) -> None:
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())
    raw["urdf"] = str((MODELS_DIR / raw["urdf"]).resolve())
    middle = {"human": ["wrist", "middle_tip"]}
    raw["vectors"] = [v | middle if v["name"] == "wrist_ring" else v for v in raw["vectors"]]
    (tmp_path / "hand.yaml").write_text(yaml.safe_dump(raw))
    report, kinds = _check(tmp_path / "hand.yaml")
    assert "fingers" in kinds
    assert any("the human middle drives 2 robot fingers (['link_11.0_tip', 'link_7.0_tip'])" in f.message
               for f in report.findings)  # fmt: skip
