"""Run ``handretarget`` in-process, capturing what it prints."""

from __future__ import annotations

import contextlib
import io

from handretarget.cli.main import main


def run_main(*args) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``handretarget ARGS``; arguments may be paths or numbers."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()
