"""The docs' generated regions (``bench/regen_docs.py``) cannot drift silently: every region has a check here.
A quick, deterministic command is rerun and its region must be its output to the letter; a slow or timed one
runs short (the same command, a few trials or frames) and its tables must have the region's column headers and,
where the short run keeps them, its row labels. No time is asserted."""

from __future__ import annotations

import importlib.util
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from handretarget.cli.main import build_parser, main
from handretarget.cli.markdown import Machine
from tests.conftest import SHARED_TRAJECTORY

REPO = Path(__file__).resolve().parents[1]


def _bench_module(name: str):
    """A script of bench/ (not a package) as a module, registered under ``bench_NAME`` (dataclasses look it up)."""
    spec = importlib.util.spec_from_file_location(f"bench_{name}", REPO / "bench" / f"{name}.py")
    module = sys.modules[spec.name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


regen = _bench_module("regen_docs")
REFERENCE = "../shared/reference/allegro_hand/allegro_hand_right.urdf"


@dataclass(frozen=True)
class Short:
    """Run the region's command with ``extra`` appended (argparse keeps an option's last value) and compare
    the tables' headers, and with ``labels`` their first column too."""

    extra: str
    labels: bool


RERUN = "rerun"
SIDE_BY_SIDE = "side_by_side"  # needs dex-retargeting's environment and minutes: its formatter on a made-up run
CHECKS = {
    "handretarget experiments reconstruction --trials 20": RERUN,
    "python bench/command_limits.py --markdown": RERUN,
    "handretarget bench --markdown": Short("--input {short} --frame wrist", labels=True),
    "handretarget bench --markdown --config allegro_right_pinch": Short("--input {short} --frame wrist", labels=True),
    "handretarget experiments grasp --trials 20 --markdown": Short("--trials 1 --objects tissue", labels=False),
    f"handretarget experiments grasp --trials 20 --markdown --urdf {REFERENCE}": Short(
        "--trials 1 --objects tissue", labels=False
    ),
    "handretarget experiments delay --trials 20": Short("--trials 1", labels=True),
    "handretarget experiments tapping --trials 20": Short("--trials 1", labels=True),
    "python bench/side_by_side.py --rounds 3 --markdown": SIDE_BY_SIDE,
}


def all_regions() -> list[tuple[str, regen.Region]]:
    return [(path.name, r) for path in regen.doc_files() for r in regen.regions(path.read_text())]


def tables(text: str, labels: bool) -> list[tuple[str, ...]]:
    """Each Markdown table of ``text``: its header row, and with ``labels`` its rows' first cells."""
    lines = text.splitlines()
    out = []
    for i in range(len(lines) - 1):
        if lines[i].startswith("|") and re.fullmatch(r"\|(---\|)+", lines[i + 1]):
            first = []
            for row in lines[i + 2 :]:
                if not row.startswith("|"):
                    break
                first.append(row.split(" | ")[0])
            out.append((lines[i], *(first if labels else ())))
    return out


def run_in_process(command: str, capsys) -> str:
    """A ``handretarget`` command in this process; a ``python bench/…`` script in its own, from the repo root."""
    argv = shlex.split(command)
    if argv[0] == "python":
        run = subprocess.run([sys.executable, *argv[1:]], cwd=REPO, capture_output=True, text=True, timeout=300)
        assert run.returncode == 0, f"{command}: {run.stderr[-2000:]}"
        return regen.body_of(run.stdout)
    assert argv[0] == "handretarget", command
    capsys.readouterr()
    assert main(argv[1:]) == 0, command
    return regen.body_of(capsys.readouterr().out)


@pytest.fixture(scope="module")
def short_input(tmp_path_factory) -> Path:
    if not SHARED_TRAJECTORY.is_file():
        pytest.skip(f"shared recording absent: {SHARED_TRAJECTORY}")
    path = tmp_path_factory.mktemp("short") / "short.npz"
    with np.load(SHARED_TRAJECTORY) as d:
        np.savez(path, keypoints=d["keypoints"][:30])
    return path


def test_every_region_has_a_check_and_a_command_that_parses():
    found = all_regions()
    assert found, "no generated region in README.md or docs/*.md"
    for name, region in found:
        assert region.command in CHECKS, f"{name}: no check in {__file__} for the region of {region.command!r}"
        argv = shlex.split(region.command)
        if argv[0] == "handretarget":
            build_parser().parse_args(argv[1:])  # exits (SystemExit) on a flag the command lacks


@pytest.mark.parametrize("command", [c for c, how in CHECKS.items() if how == RERUN])
def test_a_deterministic_region_is_its_command_output(command, capsys):
    bodies = [r.body for _, r in all_regions() if r.command == command]
    assert bodies, f"no region of {command!r}"
    out = run_in_process(command, capsys)
    for body in bodies:
        assert body == out, f"the region of {command!r} differs from its output: python bench/regen_docs.py"


@pytest.mark.parametrize("command", [c for c, how in CHECKS.items() if isinstance(how, Short)])
def test_a_slow_region_has_its_command_tables(command, capsys, short_input):
    how = CHECKS[command]
    bodies = [r.body for _, r in all_regions() if r.command == command]
    assert bodies, f"no region of {command!r}"
    out = run_in_process(f"{command} {how.extra.format(short=short_input)}", capsys)
    for body in bodies:
        assert tables(body, how.labels) == tables(out, how.labels), f"the region of {command!r}"


def test_the_side_by_side_region_has_the_script_tables():
    """Its formatter on a made-up run with every row of a real one; the script's flags from its --help."""
    command = next(c for c, how in CHECKS.items() if how == SIDE_BY_SIDE)
    sbs = _bench_module("side_by_side")
    row = {"p50": 0.1, "p99": 0.2, "fps": 300.0, "converged": 1.0, "beta": 1.6, "wrist_tip_mm": (38.0, 72.0),
           "thumb_finger_mm": (24.0, 58.0), "pinch": {"share": 0.0, "human_pinch_pairs": 4}, "jitter": 0.0045,
           "limit_violations": 0, "self_collision_frames": 5, "lag_frames": 3.0, "motion_lag_frames": 2.4}  # fmt: skip
    libs = ["ours", "ours lowpass", "ours trajectory", *sbs.DEX_MODES, sbs.LIMITED]
    part = {"beta_ours": 1.6, "joints_compared": 16, "rows": {lib: dict(row) for lib in libs}}
    report = {"recording (621 real frames)": part, "synthetic (360 frames)": part}
    out = sbs.format_markdown(report, Machine())
    (body,) = [r.body for _, r in all_regions() if r.command == command]
    assert tables(body, labels=True) == tables(out, labels=True)
    script, *flags = shlex.split(command)[1:]
    usage = subprocess.run([sys.executable, script, "--help"], cwd=REPO, capture_output=True, text=True, check=True)
    assert all(flag in usage.stdout for flag in flags if flag.startswith("--")), usage.stdout


def test_regen_rewrites_a_region_and_check_reports_the_difference(tmp_path, capsys):
    doc = tmp_path / "doc.md"
    doc.write_text("Before.\n\n<!-- generated by: echo '| a |'; echo '|---|' -->\n\n| b |\n|---|\n\n"
                   "<!-- end generated -->\n\nAfter.\n")  # fmt: skip
    assert regen.main(["--check", str(doc)]) == 1
    assert "-| b |" in capsys.readouterr().out and "| b |" in doc.read_text()  # --check writes nothing
    assert regen.main([str(doc)]) == 0
    assert doc.read_text() == ("Before.\n\n<!-- generated by: echo '| a |'; echo '|---|' -->\n\n| a |\n|---|\n\n"
                               "<!-- end generated -->\n\nAfter.\n")  # fmt: skip
    assert regen.main(["--check", str(doc)]) == 0
