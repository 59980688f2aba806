"""``handretarget init-config``: a first vector config from a URDF alone — on the Allegro it finds what the
shipped config says; on the LEAP reference it writes a config that loads, with quoted numeric joint names."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from app.cli.main import main
from app.config import MODELS_DIR
from app.retarget.mappers import load_mapper, load_mapper_config
from tests.conftest import shared_path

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
    assert raw["joint_names"] == [str(i) for i in range(16)] and "- '0'" in out.read_text()
    assert raw["vectors"][0]["links"][1] == "thumb_tip_head"
    # its root sits at the wrist, 10 cm behind the knuckle row where its palm link is: the root is the wrist
    assert raw["wrist_link"] == "base" and raw["objective"]["beta"] == pytest.approx(0.228 / 0.18, rel=0.01)
    tips = [v["links"][1] for v in raw["vectors"] if v["name"] in ("wrist_index", "wrist_middle", "wrist_ring")]
    assert tips == ["index_tip_head", "middle_tip_head", "ring_tip_head"]
    m = load_mapper(out)
    result = m.retarget_batch(shared_trajectory[:60], frame="wrist", sequence=True)
    assert result.converged.all()
