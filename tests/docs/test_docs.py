"""Every runnable block of README.md and docs/*.md runs as written, and prints what the docs show.

The blocks of one file run in order as one bash script (a variable or file one block makes is there for
the next), in a fresh directory holding copies of the repo's folders and ``../shared``; a ``python`` block
runs as its own script from there. A file whose blocks call ``127.0.0.1:8000`` gets a server started for it
on a free port, and its blocks are pointed at that port. Markers: ``markdown_blocks``.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tests.docs.markdown_blocks import Block, blocks, matches

REPO = Path(__file__).resolve().parents[2]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
COPIED = ("models", "fixtures", "urdf", "examples", "bench", "docs")
SERVER = re.compile(r"(127\.0\.0\.1|localhost):8000\b")
MARK = "@@doc-block {}@@"
TIMEOUT_S = 600


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _environment(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("HANDRETARGET_")}
    return env | {"HOME": str(home), "PATH": f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}",
                  "PYTHONUNBUFFERED": "1"}  # fmt: skip


def _workdir(tmp: Path) -> Path:
    work = tmp / "work"
    work.mkdir(parents=True)
    for name in COPIED:  # copies, so that a block writing into models/ or docs/ cannot change the repo
        shutil.copytree(REPO / name, work / name, ignore=shutil.ignore_patterns(".venv*", "__pycache__", "*.pyc"))
    shared = (REPO / ".." / "shared").resolve()
    if shared.is_dir():
        (tmp / "shared").symlink_to(shared)
    (tmp / "home").mkdir()
    return work


class _Server:
    def __init__(self, env: dict[str, str], cwd: Path):
        self.port = _free_port()
        self.log = cwd.parent / "server.log"
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "handretarget.cli.main", "serve", "--port", str(self.port)], cwd=cwd, env=env,
            stdout=self.log.open("wb"), stderr=subprocess.STDOUT,
        )  # fmt: skip
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the server exited: {self.log.read_text()[-2000:]}")
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{self.port}/health", timeout=2).close()
                return
            except OSError:
                time.sleep(0.2)
        self.close()
        raise RuntimeError("the server did not answer /health in 120 s")

    def close(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def _script(runnable: list[Block], work: Path, port: int | None) -> str:
    parts = ["set -euo pipefail"]
    for b in runnable:
        text = b.commands()
        if port is not None:
            text = SERVER.sub(f"127.0.0.1:{port}", text)
        # the newline first: a block whose last output has none (curl -s) must not glue the marker to it
        parts.append(f"echo; echo '{MARK.format(b.line)}'; echo; echo '{MARK.format(b.line)}' >&2")
        if b.lang == "python":
            script = work.parent / f"block_{b.line}.py"
            script.write_text(text)
            parts.append(f"python {script}")
        else:
            parts.append(text)
    parts.append(f"echo; echo '{MARK.format('end')}'")
    return "\n".join(parts) + "\n"


def _split(stdout: str) -> dict[str, str]:
    """The printed text of each block, by the block's line."""
    pieces = re.split(r"^@@doc-block (\w+)@@\n", stdout, flags=re.M)
    return {pieces[k]: pieces[k + 1] for k in range(1, len(pieces) - 1, 2)}


@pytest.mark.parametrize("doc", DOCS, ids=[d.name if d.parent == REPO else f"docs/{d.name}" for d in DOCS])
def test_the_runnable_blocks_run_and_print_what_the_doc_shows(doc: Path, tmp_path: Path) -> None:
    runnable = [b for b in blocks(doc) if b.runs]
    if not runnable:
        pytest.skip(f"{doc.name}: no runnable block")
    if not (REPO / ".." / "shared").is_dir() and any("../shared" in b.text for b in runnable):
        pytest.skip("../shared is absent")
    work = _workdir(tmp_path)
    env = _environment(tmp_path / "home")
    server = _Server(env, work) if any(SERVER.search(b.text) for b in runnable) else None
    try:
        run = subprocess.run(["bash", "-c", _script(runnable, work, server and server.port)], cwd=work, env=env,
                             capture_output=True, text=True, timeout=TIMEOUT_S)  # fmt: skip
    finally:
        if server is not None:
            server.close()
    printed, errors = _split(run.stdout), _split(run.stderr)
    if run.returncode != 0 or "end" not in printed:
        failed = next((b for b in reversed(runnable) if str(b.line) in printed), runnable[0])
        out, err = printed.get(str(failed.line), ""), errors.get(str(failed.line), run.stderr)
        pytest.fail(f"{failed.where}: exited {run.returncode}\n--- the block:\n{failed.text}\n--- stdout:\n"
                    f"{out[-3000:]}\n--- stderr:\n{err[-3000:]}")  # fmt: skip
    wrong = []
    for b in runnable:
        if b.output is not None and b.output.output_mode is not None:
            why = matches(b.output.text, printed[str(b.line)], b.output.output_mode)
            if why is not None:
                wrong.append(f"{b.where} ({b.output.output_mode}): {why}\n--- printed:\n{printed[str(b.line)]}")
    assert not wrong, "\n\n".join(wrong)


def test_every_block_that_does_not_run_says_why() -> None:
    """The markers parse (a malformed one raises), and a code block in a language we do not run is not left
    unmarked where it holds commands: a bare fence of shell lines should say sh."""
    commands = re.compile(r"^(\$ |handretarget |curl |python |\.venv/bin/|make )", re.M)
    for doc in DOCS:
        for b in blocks(doc):
            if b.lang in ("bash", "shell", "py", "python3"):
                raise AssertionError(f"{b.where}: fence it as sh or python so the docs test runs or marks it")
            if b.lang in ("", "text") and b.output_mode is None and commands.search(b.text):
                raise AssertionError(f"{b.where}: commands in a bare fence; fence them as sh (run or marked)")


@pytest.mark.skipif(shutil.which("bash") is None, reason="bash")
def test_a_drifted_output_or_command_fails(tmp_path: Path) -> None:
    doc = tmp_path / "drift.md"
    doc.write_text("```sh\necho 'converged 7 of 8'\n```\n<!-- output: within 5% -->\n```\nconverged 7 of 9\n```\n")
    with pytest.raises(AssertionError, match=r"drift.md:1 \(within 5%\): 9 shown, 8 printed"):
        test_the_runnable_blocks_run_and_print_what_the_doc_shows(doc, tmp_path / "a")
    doc.write_text("```sh\nhandretarget --no-such-flag\n```\n")
    with pytest.raises(pytest.fail.Exception, match=r"drift.md:1: exited 2"):
        test_the_runnable_blocks_run_and_print_what_the_doc_shows(doc, tmp_path / "b")
