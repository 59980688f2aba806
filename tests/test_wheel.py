"""The package as a user installs it: a wheel built from the project's files alone, installed into a fresh
virtual environment outside the checkout, runs ``handretarget demo`` and answers a REST call with the
configs and URDFs it carries as package data. The fresh environment borrows this one's dependencies through a
.pth line (installing torch and mediapipe again would take minutes), never the checkout itself."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import httpx
import numpy as np
import pytest

from handretarget.config import available_configs
from handretarget.server.schemas import EXAMPLE_HAND
from tests.conftest import free_port, start_server, stop_server

REPO_ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("app", "models", "urdf", "fixtures", "setup.py", "pyproject.toml", "README.md")


def _run(command: list, cwd: Path, env: dict[str, str], timeout: float = 600) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip
    assert proc.returncode == 0, f"{command}: exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, dict[str, str], Path, Path]:
    """(the fresh environment's bin/, its environment variables, an empty working folder, the wheel)."""
    tmp = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("HANDRETARGET_", "PYTHON", "VIRTUAL_ENV"))}
    env["HANDRETARGET_CACHE_DIR"] = str(tmp / "cache")
    source = tmp / "source"  # the files a wheel is built from, so the build writes nothing into the checkout
    for name in SOURCES:
        copy = shutil.copytree if (REPO_ROOT / name).is_dir() else shutil.copy2
        copy(REPO_ROOT / name, source / name, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                                 if (REPO_ROOT / name).is_dir() else {}))  # fmt: skip
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", tmp / "dist",
          source], tmp, env)  # fmt: skip
    (wheel,) = (tmp / "dist").glob("handretarget-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp, env)
    purelib = Path(_run([venv / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                        tmp, env).stdout.strip())  # fmt: skip
    (purelib / "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    _run([sys.executable, "-m", "pip", "--python", venv / "bin" / "python", "install", "-q", "--no-deps", wheel],
         tmp, env)  # fmt: skip
    _hand_over_kernels(purelib / "handretarget")
    work = tmp / "work"
    work.mkdir()
    return venv / "bin", env, work, wheel


def _hand_over_kernels(installed: Path) -> None:
    """The numba kernels this checkout has compiled, given to the installed package (same sources, given the
    same modification times, which numba's cache index checks), so the test does not compile them a second
    time; kernels that do not fit (none compiled yet, another numba) are compiled there as a user's are."""
    for cached in (REPO_ROOT / "app").glob("**/__pycache__/*.nb[ic]"):
        package_dir = cached.parent.parent.relative_to(REPO_ROOT / "app")
        (installed / package_dir / "__pycache__").mkdir(exist_ok=True)
        shutil.copy2(cached, installed / package_dir / "__pycache__" / cached.name)
    for source in (REPO_ROOT / "app").glob("**/*.py"):
        target = installed / source.relative_to(REPO_ROOT / "app")
        if target.is_file():
            stat = source.stat()
            os.utime(target, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def test_the_wheel_carries_every_shipped_config_and_urdf_and_no_generator_script(installed):
    *_, wheel = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {f"handretarget/models/{c}.yaml" for c in available_configs()} <= names
    assert {f"handretarget/urdf/{p.name}" for p in (REPO_ROOT / "urdf").glob("*.urdf")} <= names
    assert "handretarget/fixtures/synthetic_sequences.npz" in names
    assert {f"handretarget/models/gloves/{p.name}" for p in (REPO_ROOT / "models" / "gloves").glob("*.yaml")} <= names
    data_dirs = ("handretarget/urdf/", "handretarget/fixtures/", "handretarget/models/")
    assert not [n for n in names if n.startswith(data_dirs) and n.endswith(".py")]
    assert not [n for n in names if n.startswith("app/")]


def test_installed_it_imports_from_the_environment_and_runs_the_demo(installed):
    bin_dir, env, work, _ = installed
    where = _run([bin_dir / "python", "-c", "import handretarget; print(handretarget.__file__)"], work, env).stdout
    assert Path(where.strip()).is_relative_to(bin_dir.parent) and not Path(where.strip()).is_relative_to(REPO_ROOT)
    proc = _run([bin_dir / "handretarget", "demo", "-o", work / "demo.npz"], work, env)
    assert "limit violations  0" in proc.stdout and "synthetic" in proc.stdout
    with np.load(work / "demo.npz") as out:
        assert out["qpos"].shape[1] == 16 and np.isfinite(out["qpos"]).all()


def test_installed_it_serves_a_rest_call(installed):
    bin_dir, env, work, _ = installed
    port = free_port()
    with open(work / "server.log", "wb") as log:
        served = env | {"HANDRETARGET_DATA_DIR": str(work / "data"), "HANDRETARGET_PRELOAD": ""}
        proc = start_server([bin_dir / "handretarget", "serve", "--port", str(port)], log, env=served, cwd=work,
                            port=port)  # fmt: skip
    try:
        robots = httpx.get(f"http://127.0.0.1:{port}/v1/robots", timeout=10).json()
        assert "allegro_right" in json.dumps(robots)
        r = httpx.post(f"http://127.0.0.1:{port}/v1/retarget", timeout=60,
                       json={"robot": "allegro_right", "keypoints": EXAMPLE_HAND, "frame": "wrist"})  # fmt: skip
        assert r.status_code == 200, r.text
        qpos = np.asarray(r.json()["qpos"])
        assert qpos.shape == (16,) and np.isfinite(qpos).all()
    finally:
        stop_server(proc)
