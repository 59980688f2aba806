"""Every movable joint of a robot's URDF is accounted for: in joint_names, a mimic following one of them, or
held at 0 on purpose; unquoted numeric joint names are names."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from handretarget.config import MODELS_DIR
from handretarget.errors import ConfigError
from handretarget.retarget.mappers import load_mapper, load_mapper_config

URDF = Path(__file__).resolve().parents[2] / "urdf" / "allegro_hand_right.urdf"
JOINTS = [f"joint_{i}.0" for i in range(16)]


def _config(tmp_path: Path, urdf_text: str, **fields) -> Path:
    (tmp_path / "hand.urdf").write_text(urdf_text)
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text()) | {"urdf": "hand.urdf"} | fields
    path = tmp_path / "hand.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_a_movable_joint_left_out_is_refused_by_name_unless_held(tmp_path) -> None:
    text = URDF.read_text()
    path = _config(tmp_path, text, joint_names=JOINTS[:-1])
    with pytest.raises(ConfigError, match=r"movable joints \['joint_15.0'\] are neither in joint_names nor held"):
        load_mapper_config(path)
    held = _config(tmp_path, text, joint_names=JOINTS[:-1], held=["joint_15.0"])
    assert load_mapper_config(held).held == ("joint_15.0",)
    with pytest.raises(ConfigError, match=r"held: \['joint_0.0'\] are also in joint_names"):
        load_mapper_config(_config(tmp_path, text, held=["joint_0.0"]))
    with pytest.raises(ConfigError, match=r"held: \['palm'\] are not movable joints"):
        load_mapper_config(_config(tmp_path, text, held=["palm"]))


def test_a_mimic_joint_follows_its_joint_and_cannot_be_listed(tmp_path) -> None:
    mimic = URDF.read_text().replace(
        '<axis xyz="0 1 0"/>\n    <limit effort="10" lower="-0.227" upper="1.618" velocity="3.14"/>\n  </joint>',
        '<axis xyz="0 1 0"/>\n    <limit effort="10" lower="-0.227" upper="1.618" velocity="3.14"/>\n'
        '    <mimic joint="joint_2.0" multiplier="0.8" offset="0"/>\n  </joint>',
        1,
    )
    assert "<mimic" in mimic
    with pytest.raises(ConfigError, match=r"joint_names: \['joint_3.0'\] are mimic joints .*follow \['joint_2.0'\]"):
        load_mapper_config(_config(tmp_path, mimic))
    names = [j for j in JOINTS if j != "joint_3.0"]
    assert load_mapper_config(_config(tmp_path, mimic, joint_names=names)).held == ()
    held = load_mapper_config(_config(tmp_path, mimic, joint_names=names, held=["joint_3.0"],
                                      keep_apart=[], vectors=_vectors_without("link_3.0")))  # fmt: skip
    assert held.held == ("joint_3.0",)
    # a mimic of a held joint follows nothing that moves: it must be held too
    orphan = [j for j in names if j != "joint_2.0"]
    with pytest.raises(ConfigError, match=r"mimic joints \['joint_3.0'\] follow no joint of joint_names"):
        load_mapper_config(_config(tmp_path, mimic, joint_names=orphan, held=["joint_2.0"]))


def _vectors_without(link: str) -> list[dict]:
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())["vectors"]
    return [v for v in raw if link not in v["links"]]


def test_unquoted_numeric_joint_names_are_names(tmp_path) -> None:
    text = URDF.read_text()
    for i in range(16):
        text = text.replace(f'joint name="joint_{i}.0"', f'joint name="{i}"')
    path = _config(tmp_path, text, joint_names=list(range(16)))  # YAML: joint_names: [0, 1, ...], numbers
    assert "- 0\n" in path.read_text()
    m = load_mapper(path)
    assert m.joint_names == [str(i) for i in range(16)]
