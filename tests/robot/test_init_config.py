"""``handretarget init-config``: a first vector config from a URDF alone — on the Allegro it finds what the
shipped config says; on the LEAP reference it writes a config that loads, with quoted numeric joint names."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from handretarget.cli.main import main
from handretarget.config import MODELS_DIR
from handretarget.retarget.mappers import load_mapper, load_mapper_config
from handretarget.retarget.vector import Retargeter
from tests.conftest import shared_path
from tests.hands import Finger, HandSpec, hand_urdf

LEAP = shared_path("reference", "leap_hand", "leap_hand_right.urdf")


@pytest.mark.parametrize("side", ["right", "left"])
def test_on_the_allegro_it_finds_the_shipped_configs_vectors_and_frame(tmp_path, side) -> None:
    out = tmp_path / "hand.yaml"
    urdf = MODELS_DIR.parent / "urdf" / f"allegro_hand_{side}.urdf"
    assert main(["init-config", str(urdf), "-o", str(out), "--hand", side]) == 0
    generated = load_mapper_config(out)
    shipped = load_mapper_config(f"allegro_{side}")
    assert generated.wrist_link == shipped.wrist_link and generated.joint_names == shipped.joint_names
    np.testing.assert_allclose(generated.R_robot_human_rpy, shipped.R_robot_human_rpy, atol=1e-6)

    def pairs(config, group):
        return {(v.links, v.human) for v in config.vectors if v.group == group}

    for group in ("plain", "s1", "s2"):
        assert pairs(generated, group) == pairs(shipped, group), group
    assert generated.objective.beta == pytest.approx(0.2432 / 0.18, rel=0.01)  # wrist → middle tip over 0.18 m
    m = load_mapper(out)
    assert (m.q_rest >= m.lower).all() and (m.q_rest <= m.upper).all()


@pytest.mark.skipif(not LEAP.is_file(), reason="../shared reference hands absent")
def test_on_the_leap_hand_it_writes_a_config_that_retargets(tmp_path, shared_trajectory) -> None:
    out = tmp_path / "leap.yaml"
    assert main(["init-config", str(LEAP), "-o", str(out)]) == 0
    raw = yaml.safe_load(out.read_text())
    assert raw["joint_names"] == [str(i) for i in range(16)] and "['0', '1'," in out.read_text()
    assert raw["vectors"][0]["links"][1] == "thumb_tip_head"
    # its root sits at the wrist, 10 cm behind the knuckle row where its palm link is: the root is the wrist
    assert raw["wrist_link"] == "base" and raw["objective"]["beta"] == pytest.approx(0.228 / 0.18, rel=0.01)
    tips = [v["links"][1] for v in raw["vectors"] if v["name"] in ("wrist_index", "wrist_middle", "wrist_ring")]
    assert tips == ["index_tip_head", "middle_tip_head", "ring_tip_head"]
    m = load_mapper(out)
    result = m.retarget_batch(shared_trajectory[:60], frame="wrist", sequence=True)
    assert result.converged.all()


# Hands with the structures real hands have (tests/hands.py); each broke the init-config before this one.
FIVE = ("thumb", "index", "middle", "ring", "little")


def _init(tmp_path, spec: HandSpec, *extra: str) -> tuple[Path, dict]:
    urdf = hand_urdf(tmp_path / "hand.urdf", spec)
    out = tmp_path / "hand.yaml"
    assert main(["init-config", str(urdf), "-o", str(out), *extra]) == 0
    return out, yaml.safe_load(out.read_text())


def _vector(raw: dict, name: str) -> list[str]:
    return next(v["links"] for v in raw["vectors"] if v["name"] == name)


def test_a_finger_of_one_driven_joint_and_its_mimic_followers_is_a_finger(tmp_path, synthetic_sequences) -> None:
    """The Inspire's and the Ability's fingers: one driven flexion, the others mimic it."""
    fingers = tuple(Finger(n, ("none", "driven", "mimic", "mimic")) for n in FIVE)
    out, raw = _init(tmp_path, HandSpec(fingers=fingers))
    assert raw["joint_names"] == [f"{n}_mcp" for n in FIVE]
    assert [_vector(raw, f"wrist_{n}")[1] for n in FIVE] == [f"{n}_tip" for n in FIVE]
    assert _vector(raw, "wrist_index_pip")[1] == "index_pip_link"
    assert _vector(raw, "wrist_thumb_ip")[1] == "thumb_dip_link"
    result = load_mapper(out).retarget_batch(synthetic_sequences["open_close"], frame="wrist", sequence=True)
    assert result.converged.mean() >= 0.99
    closed = result.qpos[len(result.qpos) // 2]  # the fist
    assert (closed[1:] > 0.5).all(), closed  # every finger flexes with the human's


def test_movable_joints_between_the_root_and_the_palm_are_held(tmp_path, capsys) -> None:
    """The Shadow hand: its palm sits behind two wrist joints the retargeter must not drive."""
    out, raw = _init(tmp_path, HandSpec(wrist_joints=2))
    assert raw["held"] == ["wrist_0", "wrist_1"] and not {"wrist_0", "wrist_1"} & set(raw["joint_names"])
    assert "# movable joints between the root and the palm" in out.read_text()
    assert "held (between the root and the palm): wrist_0, wrist_1" in capsys.readouterr().err
    m = load_mapper(out)
    assert len(m.joint_names) == 20 and raw["wrist_link"] in ("palm", "forearm_1")


def test_the_pip_and_dip_points_sit_at_the_knuckles_of_a_partly_mimic_finger(tmp_path) -> None:
    """The Schunk SVH's fingers: abduction, two driven flexions and a mimic DIP. Counting the driven joints
    alone put each point one knuckle too close to the palm."""
    fingers = tuple(Finger(n, ("driven", "driven", "driven", "mimic")) for n in FIVE)
    _, raw = _init(tmp_path, HandSpec(fingers=fingers))
    for n in FIVE[1:]:
        assert [_vector(raw, f"wrist_{n}_{k}")[1] for k in ("pip", "dip")] == [f"{n}_pip_link", f"{n}_dip_link"]
    assert [_vector(raw, f"wrist_thumb_{k}")[1] for k in ("mcp", "ip")] == ["thumb_pip_link", "thumb_dip_link"]
    assert raw["keep_apart"]["points"]["ring"] == ["ring_pip_link", "ring_dip_link", "ring_tip"]


def test_fingers_are_named_by_their_place_not_counted(tmp_path, capsys) -> None:
    """Five fingers of which the ring has one driven joint (the SVH's): it is still the ring; a hand without a
    ring finger (a gap where it would be) names its outer finger the little one, and says what is missing."""
    fingers = tuple(Finger(n, ("none", "driven", "mimic", "mimic") if n == "ring" else ("driven",) * 4) for n in FIVE)
    _, raw = _init(tmp_path, HandSpec(fingers=fingers))
    assert [_vector(raw, f"wrist_{n}")[1] for n in FIVE] == [f"{n}_tip" for n in FIVE]
    assert "warning" not in capsys.readouterr().err
    (tmp_path / "gap").mkdir()
    _, raw = _init(tmp_path / "gap", HandSpec(fingers=tuple(map(Finger, ("thumb", "index", "middle", "little")))))
    assert _vector(raw, "wrist_little")[1] == "little_tip"
    assert not any(v["name"] == "wrist_ring" for v in raw["vectors"])
    assert "warning: no robot finger follows the human ring" in capsys.readouterr().err


def test_a_rest_pose_overlap_is_written_and_left_out_of_the_check(tmp_path, synthetic_sequences, capsys) -> None:
    """A link that overlaps the palm at rest (the Inspire's thumb base, the Shadow's): init-config samples it
    as always in contact, so the check no longer calls every frame colliding."""
    out, raw = _init(tmp_path, HandSpec(thumb_overlaps_palm=True))
    assert ["palm", "thumb_mcp_link"] in raw["sim"]["ignore_collisions"]
    np.savez(tmp_path / "in.npz", keypoints=synthetic_sequences["open_close"][::4])
    traj = tmp_path / "out.npz"
    assert main(["retarget", str(tmp_path / "in.npz"), "-o", str(traj), "--config", str(out), "--frame", "wrist"]) == 0
    capsys.readouterr()

    def colliding(config: Path) -> dict:
        assert main(["check", str(traj), "--config", str(config)]) == 0
        return json.loads(capsys.readouterr().out)

    assert "palm|thumb_mcp_link" not in colliding(out)["colliding_pairs_max_depth_mm"]
    without = tmp_path / "without.yaml"
    without.write_text(yaml.safe_dump({**raw, "sim": {}, "urdf": str(tmp_path / "hand.urdf")}))
    assert colliding(without)["self_collision_frames"] == 30  # every frame, through the overlap alone


def test_a_hand_with_glb_and_stl_meshes_goes_from_init_config_to_the_check(tmp_path, synthetic_sequences, capsys):
    """The Inspire's visuals are .glb, which PyBullet cannot read: init-config, retarget and check all run, and
    check-config finds every mesh readable."""
    import trimesh

    trimesh.creation.box((0.02, 0.08, 0.07)).export(tmp_path / "palm.glb")
    trimesh.creation.box((0.02, 0.08, 0.07)).export(tmp_path / "palm.stl")
    out, raw = _init(tmp_path, HandSpec(visual_mesh="palm.glb", collision_mesh="palm.stl"))
    np.savez(tmp_path / "in.npz", keypoints=synthetic_sequences["wave"][::6])
    traj = tmp_path / "out.npz"
    assert main(["retarget", str(tmp_path / "in.npz"), "-o", str(traj), "--config", str(out), "--frame", "wrist"]) == 0
    capsys.readouterr()
    assert main(["check", str(traj), "--config", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 20
    assert main(["check-config", str(out), "-o", str(tmp_path / "hand.png")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["missing_meshes"] == [] and summary["unreadable_meshes"] == [] and summary["warnings"] == []


def test_a_generated_config_is_smooth_without_edits(tmp_path, synthetic_sequences) -> None:
    """The defaults (objective weights, One-Euro filter) are what beat dex-retargeting on six hands: a generated
    config streams a noisy sequence with a fraction of the jitter of the paper's objective unfiltered."""
    out, _ = _init(tmp_path, HandSpec())
    keypoints = np.concatenate([synthetic_sequences[k] for k in ("open_close", "pinch", "wave")])

    def jitter(m) -> float:
        q = np.stack([m.retarget(p, frame="wrist").qpos for p in keypoints])
        return float(np.abs(np.diff(q, n=2, axis=0)).mean())

    paper = {"tip_weight": 1.0, "pair_weight": 1.0, "w_s1": 200.0, "w_s2": 400.0, "smoothness": 0.03}
    objective = load_mapper_config(out).objective.model_dump() | paper
    generated = jitter(load_mapper(out))
    unfiltered = jitter(Retargeter(load_mapper_config(out, filter={"kind": "none"}, objective=objective)))
    assert generated < 0.5 * unfiltered, (generated, unfiltered)


def _without(urdf: Path, *names: str) -> Path:
    """``urdf`` less the links and joints named (a URDF written without them)."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(urdf)
    for e in [e for e in tree.getroot() if e.attrib.get("name") in names]:
        tree.getroot().remove(e)
    tree.write(urdf)
    return urdf


def test_a_finger_that_ends_at_its_only_joint_is_refused_naming_it(tmp_path, capsys) -> None:
    fingers = tuple(Finger(n, ("none", "driven", "none", "none") if n == "ring" else ("driven",) * 4) for n in FIVE)
    urdf = _without(hand_urdf(tmp_path / "hand.urdf", HandSpec(fingers=fingers)), "ring_tip", "ring_tip_joint")
    assert main(["init-config", str(urdf), "-o", str(tmp_path / "hand.yaml")]) == 2
    err = capsys.readouterr().err
    assert "the finger ending at 'ring_mcp_link' has no link beyond its first joint ('ring_mcp')" in err
    assert "give it a fixed tip link" in err and not (tmp_path / "hand.yaml").exists()


def test_a_finger_without_a_tip_link_keeps_its_tip_out_of_its_middle_points(tmp_path) -> None:
    urdf = _without(hand_urdf(tmp_path / "hand.urdf"), "index_tip", "index_tip_joint")
    out = tmp_path / "hand.yaml"
    assert main(["init-config", str(urdf), "-o", str(out)]) == 0
    raw = yaml.safe_load(out.read_text())
    assert _vector(raw, "wrist_index")[1] == "index_dip_link" and _vector(raw, "wrist_index_pip")[1] == "index_pip_link"
    assert not any(v["name"] == "wrist_index_dip" for v in raw["vectors"])


def test_the_thumb_is_named_by_its_links_else_by_opposition_and_a_two_finger_guess_is_said(tmp_path, capsys) -> None:
    """Two fingers oppose each other alike: only a name tells the thumb; a hand that names none gets a warning."""
    two = HandSpec(fingers=(Finger("index"), Finger("thumb")))  # the thumb second in the URDF
    urdf = hand_urdf(tmp_path / "hand.urdf", two)
    _, raw = _init(tmp_path, two)
    assert _vector(raw, "wrist_thumb")[1] == "thumb_tip" and "by the URDF's order" not in capsys.readouterr().err
    urdf.write_text(urdf.read_text().replace("thumb", "digit"))
    assert main(["init-config", str(urdf), "-o", str(tmp_path / "unnamed.yaml")]) == 0
    assert "warning: the thumb is the finger ending at" in capsys.readouterr().err
    five = hand_urdf(tmp_path / "five.urdf")  # five fingers, none named: the opposing one
    five.write_text(five.read_text().replace("thumb", "digit"))
    assert main(["init-config", str(five), "-o", str(tmp_path / "five.yaml")]) == 0
    assert _vector(yaml.safe_load((tmp_path / "five.yaml").read_text()), "wrist_thumb")[1] == "digit_tip"
