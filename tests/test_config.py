"""Reading configs: names or paths, ``mirror_of`` with ``swap_links``, errors that name the file and field."""

import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from handretarget.config import MODELS_DIR, URDF_DIR_VAR, load_config, read_config
from handretarget.errors import ConfigError, UnknownRobot, UrdfMissing
from handretarget.retarget.mappers import load_mapper_config
from handretarget.retarget.vector_config import VectorConfig
from tests.conftest import BROUGHT_CONFIGS, BROUGHT_URDFS

URDF = (MODELS_DIR / "../urdf/allegro_hand_left.urdf").resolve()
SYNTHETIC = MODELS_DIR.parent / "fixtures" / "synthetic_sequences.npz"


def _write(folder: Path, name: str, raw: dict) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_mirror_inherits_flips_the_side_swaps_links_and_lets_fields_override(tmp_path: Path) -> None:
    right = load_config(VectorConfig, "allegro_right")
    swap = [["link_3.0_tip", "link_11.0_tip"]]
    raw = {"name": "mine", "mirror_of": "allegro_right", "urdf": str(URDF), "swap_links": swap, "q_rest": [0.1] * 16}
    path = _write(tmp_path, "mine", raw)
    mine = load_config(VectorConfig, path)
    assert (mine.name, mine.hand, mine.urdf, mine.q_rest) == ("mine", "left", URDF, (0.1,) * 16)
    index = {v.name: v for v in mine.vectors}
    assert index["wrist_index"].links == ("wrist", "link_11.0_tip")  # swapped
    assert index["wrist_ring"].links == ("wrist", "link_3.0_tip")  # the other way too
    assert index["wrist_index_pip"].links == ("wrist", "link_2.0")  # not named in swap_links: kept
    assert index["wrist_index"].human == (0, 8)  # human ends are not links
    assert mine.keep_apart[0].links == right.keep_apart[0].links
    assert len(mine.keep_apart) == len(right.keep_apart) == 88


def test_mirror_of_a_name_beside_the_file_first(tmp_path: Path) -> None:
    base = yaml.safe_load((MODELS_DIR / "three_finger.yaml").read_text())
    base["urdf"] = str((MODELS_DIR / base["urdf"]).resolve())
    _write(tmp_path, "three", base | {"name": "three"})
    path = _write(tmp_path, "three_left", {"name": "three_left", "mirror_of": "three"})
    config = load_mapper_config(path)
    assert (config.name, config.hand, config.mapper) == ("three_left", "left", "five_to_three")
    assert config.sim.max_force == 2.0


@pytest.mark.parametrize(
    ("raw", "error", "match"),
    [
        ({"name": "x", "mirror_of": "nope"}, UnknownRobot, r"unknown robot config 'nope'.*allegro_right"),
        ({"name": "x", "mirror_of": "allegro_right", "swap_links": [["a"]]}, ConfigError,
         r"swap_links: expected a list"),
        ({"name": "x", "mirror_of": "allegro_right", "swap_links": [["a", "b"], ["b", "c"]]}, ConfigError,
         r"swap_links: a link appears in more than one pair"),
        ({"name": "x", "swap_links": [["a", "b"]]}, ConfigError, r"swap_links: only with mirror_of"),
        ({"name": "x", "mirror_of": "x"}, ConfigError, r"mirror_of: 'x' leads back to itself"),
    ],
    ids=["unknown_base", "bad_swap", "swap_twice", "swap_alone", "cycle"],
)  # fmt: skip
def test_bad_mirror_names_the_problem(tmp_path: Path, raw: dict, error, match: str) -> None:
    with pytest.raises(error, match=match):
        read_config(_write(tmp_path, "x", raw))


def test_the_shipped_left_config_is_the_right_one_mirrored() -> None:
    right, left = (load_config(VectorConfig, f"allegro_{s}") for s in ("right", "left"))
    assert (left.hand, left.urdf.name) == ("left", "allegro_hand_left.urdf")
    assert left.joint_names == right.joint_names and left.objective == right.objective


# A config whose URDF the user brings: ${urdf_dir}/NAME/FILE.urdf under HANDRETARGET_URDF_DIR (--urdf-dir).
@pytest.mark.parametrize("name", BROUGHT_CONFIGS)
def test_a_shipped_hand_whose_urdf_is_absent_names_the_file_it_expects(name, monkeypatch, tmp_path) -> None:
    hand, side = name.rsplit("_", 1)
    expected = f"{BROUGHT_URDFS[hand]}_{side}.urdf"
    monkeypatch.delenv(URDF_DIR_VAR, raising=False)
    unset = rf"reads '{expected}' from the URDF folder, which is not set: set {URDF_DIR_VAR} "
    with pytest.raises(UrdfMissing, match=unset):
        read_config(name)
    monkeypatch.setenv(URDF_DIR_VAR, str(tmp_path))
    with pytest.raises(UrdfMissing, match=rf"expected '{tmp_path / expected}'.*which is not there"):
        load_mapper_config(name)


def test_a_config_reads_its_urdf_from_the_folder_the_user_names(tmp_path, monkeypatch, capsys) -> None:
    """init-config writes ${urdf_dir}/… as given; the loader, the CLI's --urdf-dir and the variable find it."""
    from handretarget.cli.main import main
    from tests.hands import hand_urdf

    folder = tmp_path / "hands"
    (folder / "my_hand").mkdir(parents=True)
    urdf = hand_urdf(folder / "my_hand" / "my_hand_right.urdf")
    config = tmp_path / "models" / "my_hand.yaml"
    config.parent.mkdir()
    monkeypatch.delenv(URDF_DIR_VAR, raising=False)
    init = ["init-config", "${urdf_dir}/my_hand/my_hand_right.urdf", "-o", str(config), "--urdf-dir", str(folder)]
    assert main(init) == 0
    assert URDF_DIR_VAR not in os.environ  # main() leaves the environment as it found it
    assert "urdf: ${urdf_dir}/my_hand/my_hand_right.urdf\n" in config.read_text()
    monkeypatch.setenv(URDF_DIR_VAR, str(folder))
    assert load_mapper_config(config).urdf == urdf.resolve()
    monkeypatch.delenv(URDF_DIR_VAR)
    np.savez(tmp_path / "in.npz", keypoints=np.load(SYNTHETIC)["wave"][:5])
    out = tmp_path / "out.npz"
    retarget = ["retarget", str(tmp_path / "in.npz"), "-o", str(out), "--config", str(config), "--frame", "wrist"]
    assert main(retarget) == 2 and "which is not set" in capsys.readouterr().err and not out.exists()
    assert main([*retarget, "--urdf-dir", str(folder)]) == 0 and out.is_file()


def test_a_folder_of_the_users_configs_comes_first_and_its_configs_extend_shipped_ones(tmp_path, monkeypatch,
                                                                                         capsys) -> None:  # fmt: skip
    """HANDRETARGET_MODELS adds folders in front of the shipped configs (docs/configs.md); it used to replace
    them, so ``extends: leap_right`` of a config in the folder failed."""
    from handretarget.cli.main import main
    from handretarget.config import available_configs
    from handretarget.retarget.mappers import load_mapper

    mine, more = tmp_path / "mine", tmp_path / "more"
    mine.mkdir(), more.mkdir()
    urdf = (MODELS_DIR / "../urdf/leap_hand_right.urdf").resolve()
    (mine / "my_leap.yaml").write_text(f"extends: leap_right\nname: my_leap\nurdf: {urdf}\n")
    (more / "my_leap.yaml").write_text("extends: allegro_right\nname: my_leap\n")  # later folder: not taken
    monkeypatch.setenv("HANDRETARGET_MODELS", os.pathsep.join([str(mine), str(more)]))
    names = available_configs()
    assert {"my_leap", "leap_right", "allegro_right"} <= set(names) and names.count("my_leap") == 1
    hands = np.load(SYNTHETIC)["wave"][:5]
    q_mine = load_mapper("my_leap").retarget_batch(hands, frame="wrist").qpos
    q_shipped = load_mapper("leap_right").retarget_batch(hands, frame="wrist").qpos
    assert q_mine.shape == (5, 16) and np.array_equal(q_mine, q_shipped)
    np.savez(tmp_path / "five.npz", keypoints=hands)
    out = tmp_path / "out.npz"
    retarget = ["retarget", str(tmp_path / "five.npz"), "-o", str(out), "--config", "my_leap", "--frame", "wrist"]
    assert main(retarget) == 0
    assert np.array_equal(np.load(out)["qpos"], q_shipped), capsys.readouterr().err
