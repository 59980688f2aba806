"""The vector config a person writes: human ends by name, keep-apart groups expanded by the loader."""

import json
from pathlib import Path

import pytest
import yaml

from handretarget.config import MODELS_DIR, load_config
from handretarget.errors import ConfigError
from handretarget.objective.params import ObjectiveParams
from handretarget.retarget.vector import Retargeter
from handretarget.retarget.vector_config import VECTOR_FILTER, KeepApartGroups, VectorConfig
from handretarget.solver.params import SolverParams

# The Allegro configs as they were written out by hand (88 explicit keep-apart pairs each, keypoint indices):
# the group form and the names must expand to exactly this, in this order (the objective's rows follow it).
BEFORE = json.loads((Path(__file__).parent / "data" / "allegro_configs_before_groups.json").read_text())


@pytest.mark.parametrize("side", ["right", "left"])
def test_allegro_configs_expand_to_the_explicit_lists(side: str) -> None:
    config = load_config(VectorConfig, f"allegro_{side}")
    assert config.hand == side
    pairs = [[k.links[0], k.links[1], k.distance] for k in config.keep_apart]
    assert len(pairs) == 88 and pairs == BEFORE[side]["keep_apart"]
    assert {k.weight for k in config.keep_apart} == {100.0}
    group = [{"group": v.group} if v.group != "plain" else {} for v in config.vectors]
    vectors = [
        {"name": v.name, "links": list(v.links), "human": list(v.human)} | g
        for v, g in zip(config.vectors, group, strict=True)
    ]
    assert vectors == BEFORE[side]["vectors"]


def test_allegro_configs_are_short() -> None:
    """A config says only what differs from the defaults: no restated blocks, no restated default values."""
    defaults = {"objective": ObjectiveParams(), "solver": SolverParams(), "filter": VECTOR_FILTER}
    for name, most in (("allegro_right", 45), ("allegro_left", 10), ("allegro_right_pinch", 10)):
        lines = (MODELS_DIR / f"{name}.yaml").read_text().splitlines()
        assert len(lines) <= most, (name, len(lines))
        raw = yaml.safe_load("\n".join(lines))
        assert "R_robot_human_rpy" not in raw, name
        for block, default in defaults.items():
            restated = {k for k, v in raw.get(block, {}).items() if getattr(default, k) == v}
            assert not restated, (name, block, restated)


def _write(tmp_path: Path, **changes) -> Path:
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())
    raw["urdf"] = str((MODELS_DIR / raw["urdf"]).resolve())
    raw.update(changes)
    path = tmp_path / "hand.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_human_ends_by_mediapipe_name_or_index(tmp_path: Path) -> None:
    vectors = [
        {"name": "a", "links": ["wrist", "link_3.0_tip"], "human": ["WRIST", "INDEX_FINGER_TIP"]},
        {"name": "b", "links": ["wrist", "link_11.0_tip"], "human": [0, "pinky_tip"]},
        {"name": "c", "links": ["wrist", "link_15.0_tip"], "human": ["wrist", "thumb_tip"]},
    ]
    config = load_config(VectorConfig, _write(tmp_path, vectors=vectors, keep_apart=[]))
    assert [v.human for v in config.vectors] == [(0, 8), (0, 20), (0, 4)]


@pytest.mark.parametrize(
    ("human", "match"),
    [
        (["wrist", "index_knuckle"], r"keypoint 'index_knuckle': not one of \['wrist', 'thumb_cmc'"),
        ([0, 21], r"keypoint index 21 is outside 0..20"),
        (["wrist", "wrist"], "its two ends must differ"),
    ],
)
def test_bad_human_end_names_the_valid_ones(tmp_path: Path, human, match: str) -> None:
    vectors = [{"name": "a", "links": ["wrist", "link_3.0_tip"], "human": human}]
    with pytest.raises(ConfigError, match=match):
        load_config(VectorConfig, _write(tmp_path, vectors=vectors, keep_apart=[]))


def test_groups_pair_every_point_less_the_skipped_ones() -> None:
    groups = KeepApartGroups(
        distance=0.02, weight=5.0, points={"a": ("p", "q"), "b": ("r", "s", "t")}, pairs=(("a", "b"),),
        skip=(("s", "q"),),
    )  # fmt: skip
    got = [(k.links, k.distance, k.weight) for k in groups.expand()]
    assert [links for links, _, _ in got] == [("p", "r"), ("p", "s"), ("p", "t"), ("q", "r"), ("q", "t")]
    assert {(d, w) for _, d, w in got} == {(0.02, 5.0)}


@pytest.mark.parametrize(
    ("keep_apart", "match"),
    [
        ({"distance": 0.03, "points": {"a": ["link_3.0"]}, "pairs": [["a", "thumb"]]}, r"\['thumb'\] not among"),
        (
            {"distance": 0.03, "points": {"a": ["link_3.0"], "b": ["link_7.0"]}, "pairs": [["a", "b"]],
             "skip": [["link_3.0", "link_9.0"]]},
            r"skip \['link_3.0', 'link_9.0'\]: \['link_9.0'\] is in no point group",
        ),
        ({"points": {"a": ["link_3.0"]}, "pairs": []}, r"keep_apart.distance\s+Field required"),
    ],
    ids=["unknown_group", "unknown_skip_point", "no_distance"],
)  # fmt: skip
def test_bad_groups_name_the_problem(tmp_path: Path, keep_apart, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load_config(VectorConfig, _write(tmp_path, keep_apart=keep_apart))


def _write_config(tmp_path: Path, edit) -> Path:
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())
    raw["urdf"] = str((MODELS_DIR / raw["urdf"]).resolve())
    edit(raw)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_written_config_copy_loads(tmp_path: Path) -> None:
    """The control for the two tests below: the copy itself is valid, so their edit is what fails."""
    r = Retargeter.load(_write_config(tmp_path, lambda raw: None))
    assert r.joint_names == [f"joint_{i}.0" for i in range(16)]


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda raw: raw.update(colour="red"), r"colour\s+Extra inputs are not permitted"),
        (lambda raw: raw.update(objective={"betta": 1.0}), r"objective\.betta\s+Extra inputs are not permitted"),
        (
            lambda raw: raw["vectors"].append(
                {"name": "index_thumb_mcp", "links": ["link_3.0_tip", "link_14.0"], "human": [8, 2], "group": "s2"}
            ),
            r"s2 vector 'index_thumb_mcp' joins \('link_3.0_tip', 'link_14.0'\); both must start an s1 vector",
        ),
        (
            lambda raw: raw.update(keep_apart=[{"links": ["link_3.0@0,0", "link_7.0"], "distance": 0.03}]),
            r"point 'link_3.0@0,0': expected link@x,y,z",
        ),
        (
            lambda raw: raw.update(keep_apart=[{"links": ["link_3.0@0,0,0.01", "link_99.0"], "distance": 0.03}]),
            r"link 'link_99.0' is not in",
        ),
        (lambda raw: raw.update(keep_apart=[{"links": ["link_3.0", "link_3.0"], "distance": 0.03}]), "must differ"),
        (lambda raw: raw.update(regularize="previous"), r"regularize\s+Extra inputs are not permitted"),
        (lambda raw: raw.update(q_rest=[float("nan")] * 16), r"q_rest: \[nan, .* not a finite number"),
        (lambda raw: raw.update(R_robot_human_rpy=[0.0, float("inf"), 0.0]), "R_robot_human_rpy: .* not a finite"),
    ],
    ids=[
        "unknown_field",
        "unknown_objective_field",
        "s2_without_s1",
        "bad_point",
        "unknown_point_link",
        "same_link_twice",
        "regularize_is_gone",
        "q_rest_not_finite",
        "rpy_not_finite",
    ],
)
def test_bad_config_raises_config_error(tmp_path: Path, edit, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        Retargeter.load(_write_config(tmp_path, edit))


def test_keep_apart_rows_between_links_always_in_contact_are_dropped(tmp_path: Path) -> None:
    """sim.ignore_collisions names pairs the check leaves out; the objective leaves out their keep-apart rows
    too (a point link@x,y,z counts as its link), in the group form and the list form alike."""
    plain = load_config(VectorConfig, _write(tmp_path, name="plain"))
    touching = {"ignore_collisions": [["link_7.0", "link_3.0"]]}
    config = load_config(VectorConfig, _write(tmp_path, name="touching", sim=touching))

    def between(c, a: str, b: str) -> int:
        return sum({x.partition("@")[0] for x in k.links} == {a, b} for k in c.keep_apart)

    assert between(plain, "link_3.0", "link_7.0") == 4 and between(config, "link_3.0", "link_7.0") == 0
    assert len(config.keep_apart) == len(plain.keep_apart) - 4
    rows = [{"links": list(k.links), "distance": k.distance} for k in plain.keep_apart]
    listed = load_config(VectorConfig, _write(tmp_path, name="listed", sim=touching, keep_apart=rows))
    assert listed.keep_apart == config.keep_apart


@pytest.mark.parametrize(
    ("given", "kind", "min_cutoff", "beta"),
    [(None, "one_euro", 0.3, 0.35), ({"beta": 0.5}, "one_euro", 0.3, 0.5), ({"kind": "none"}, "none", 0.3, 0.35),
     ({"kind": "lowpass", "alpha": 0.2}, "lowpass", 0.3, 0.35)],
)  # fmt: skip
def test_a_filter_mapping_changes_the_vector_default_only_where_it_says(tmp_path, given, kind, min_cutoff, beta):
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())
    raw.pop("filter")
    if given is not None:
        raw["filter"] = given
    raw["urdf"] = str((MODELS_DIR / raw["urdf"]).resolve())
    (tmp_path / "hand.yaml").write_text(yaml.safe_dump(raw))
    f = load_config(VectorConfig, tmp_path / "hand.yaml").filter
    assert (f.kind, f.min_cutoff, f.beta) == (kind, min_cutoff, beta)
