"""``handretarget check-config``: a JSON summary and nothing else on stdout, warnings with what to do on stderr,
a picture; exit 0 once checked (warnings or not), 2 on a config or URDF it cannot read."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.image
import numpy as np
import yaml

from handretarget.cli.main import main
from handretarget.config import MODELS_DIR

REPO_ROOT = Path(__file__).resolve().parents[2]
URDF = REPO_ROOT / "urdf" / "allegro_hand_right.urdf"


def _broken(tmp_path: Path) -> Path:
    """The right Allegro with joint_15.0 left out of joint_names and a mesh that is not there."""
    tree = ET.parse(URDF)
    link = next(e for e in tree.getroot().findall("link") if e.attrib["name"] == "link_3.0")
    ET.SubElement(ET.SubElement(ET.SubElement(link, "visual"), "geometry"), "mesh", filename="meshes/gone.stl")
    tree.write(tmp_path / "hand.urdf")
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text())
    raw |= {"urdf": "hand.urdf", "joint_names": raw["joint_names"][:-1]}
    path = tmp_path / "hand.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def test_a_real_process_prints_only_json_and_draws_the_picture(tmp_path) -> None:
    out = tmp_path / "hand.png"
    proc = subprocess.run(
        [sys.executable, "-m", "handretarget.cli.main", "check-config", "allegro_right", "-o", str(out)],
        cwd=REPO_ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["warnings"] == [] and summary["picture"] == str(out) and summary["loads"]
    assert summary["fist"]["converged"] and len(summary["fist"]["qpos"]) == 16
    image = matplotlib.image.imread(out)
    assert image.shape[0] >= 800 and image.shape[1] >= 800
    colours = np.unique((image[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 100 and out.stat().st_size > 50_000  # drawn, not a blank page


def test_a_broken_config_warns_on_stderr_and_still_checks(tmp_path, capsys) -> None:
    out = tmp_path / "deep" / "broken.png"
    assert main(["check-config", str(_broken(tmp_path)), "-o", str(out)]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert [w["kind"] for w in summary["warnings"]] == ["joints", "meshes"]
    assert summary["joints"]["unused"] == ["joint_15.0"] and summary["missing_meshes"] == ["meshes/gone.stl"]
    assert not summary["loads"] and "joint_15.0" in summary["load_error"]
    assert len(summary["fist"]["qpos"]) == 15 and out.is_file()
    assert captured.err.count("handretarget: warning:") == 2 and captured.err.count("what to do:") == 2
    assert "meshes/gone.stl" in captured.err


def test_the_picture_defaults_to_the_configs_name(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["check-config", "allegro_left"]) == 0
    assert json.loads(capsys.readouterr().out)["picture"] == "allegro_left.png"
    assert (tmp_path / "allegro_left.png").stat().st_size > 50_000


def test_an_unreadable_config_or_urdf_exits_2_with_a_message(tmp_path, capsys) -> None:
    assert main(["check-config", str(tmp_path / "none.yaml"), "-o", str(tmp_path / "a.png")]) == 2
    assert "handretarget: error: unknown robot config" in capsys.readouterr().err
    path = _broken(tmp_path)
    (tmp_path / "hand.urdf").write_text("<robot><link name='a'>")
    assert main(["check-config", str(path), "-o", str(tmp_path / "a.png")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "could not be read" in captured.err
    assert not (tmp_path / "a.png").exists()


def test_a_config_the_retargeter_cannot_build_still_draws_its_zero_pose(tmp_path, capsys) -> None:
    raw = yaml.safe_load((MODELS_DIR / "allegro_right.yaml").read_text()) | {"urdf": str(URDF)}
    raw["vectors"][1]["links"] = ["wrist", "link_3.0_tpi"]
    path = tmp_path / "hand.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    assert main(["check-config", str(path), "-o", str(tmp_path / "a.png")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [w["kind"] for w in summary["warnings"]] == ["links", "fist"] and "fist" not in summary
    assert (tmp_path / "a.png").stat().st_size > 50_000
