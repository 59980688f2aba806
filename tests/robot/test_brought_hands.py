"""The shipped configs of the hands whose URDF the user brings are what init-config writes from those URDFs.

The URDFs (dex-urdf's robots/hands) are not in the project, nor in CI: set HANDRETARGET_TEST_URDF_DIR to a copy
of that folder to run these (HANDRETARGET_URDF_DIR itself is cleared for every test, tests/conftest.py)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import yaml

from handretarget.cli.main import main
from handretarget.config import MODELS_DIR, URDF_DIR_VAR
from handretarget.retarget.mappers import load_mapper_config
from handretarget.retarget.vector_config import VectorConfig
from tests.conftest import BROUGHT_CONFIGS, BROUGHT_URDFS

FOLDER = os.environ.get("HANDRETARGET_TEST_URDF_DIR")
pytestmark = pytest.mark.skipif(not FOLDER, reason="HANDRETARGET_TEST_URDF_DIR (dex-urdf's robots/hands) is unset")


@pytest.mark.parametrize("name", BROUGHT_CONFIGS)
def test_the_shipped_config_is_what_init_config_writes(name, tmp_path, monkeypatch) -> None:
    hand, side = name.rsplit("_", 1)
    urdf = f"${{urdf_dir}}/{BROUGHT_URDFS[hand]}_{side}.urdf"
    out = tmp_path / f"{name}.yaml"
    assert main(["init-config", urdf, "-o", str(out), "--name", name, "--hand", side, "--urdf-dir", FOLDER]) == 0
    monkeypatch.setenv(URDF_DIR_VAR, FOLDER)
    shipped = load_mapper_config(name)
    raw = yaml.safe_load(out.read_text()) | {"urdf": str(shipped.urdf)}
    assert shipped == VectorConfig.model_validate(raw)
    if "mirror_of" not in yaml.safe_load((MODELS_DIR / f"{name}.yaml").read_text()):
        assert Path(MODELS_DIR / f"{name}.yaml").read_text() == out.read_text().replace(str(tmp_path), "models")
