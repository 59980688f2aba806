"""``handretarget``: the command line. Each subcommand lives in its own module; errors are reported here.

Exit codes: 0 done, 2 a usage error or an input/config problem (``handretarget: error: <message>``, no
traceback). Anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from handretarget.cli import (
    bench_cmd,
    calibrate_cmd,
    check_cmd,
    check_config_cmd,
    dataset_cmd,
    demo_cmd,
    exo_cmd,
    experiments_cmd,
    export_cmd,
    init_config_cmd,
    live_cmd,
    record_cmd,
    recordings_cmd,
    render_cmd,
    retarget_cmd,
    serve_cmd,
    video_cmd,
    view_cmd,
)
from handretarget.config import URDF_DIR_VAR
from handretarget.errors import RetargetError

EXIT_USAGE = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="handretarget", description="Human hand keypoints → robot hand joints.")
    parser.set_defaults(urdf_dir=None)  # a nested subcommand's own --urdf-dir fills it (SUPPRESS keeps None there)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    commands = (
        retarget_cmd, bench_cmd, demo_cmd, video_cmd, serve_cmd, check_cmd, render_cmd, calibrate_cmd, exo_cmd,
        experiments_cmd, init_config_cmd, check_config_cmd, record_cmd, recordings_cmd,
        export_cmd, live_cmd, dataset_cmd, view_cmd,
    )  # fmt: skip
    for command in commands:
        command.add_parser(sub)
    for p in _leaf_parsers(sub):  # every command may load a config whose URDF the user brings
        p.add_argument("--urdf-dir", metavar="DIR", default=argparse.SUPPRESS,
                       help=f"the folder of the URDFs you bring, laid out like dex-urdf's robots/hands (sets "
                       f"{URDF_DIR_VAR}; configs name files there as ${{urdf_dir}}/NAME/FILE.urdf)")  # fmt: skip
    return parser


def _leaf_parsers(sub: argparse._SubParsersAction) -> list[argparse.ArgumentParser]:
    """The parsers of ``sub``'s commands, a command with subcommands of its own (experiments) by theirs."""
    leaves = []
    for p in sub.choices.values():
        nested = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        leaves += [x for n in nested for x in _leaf_parsers(n)] if nested else [p]
    return leaves


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error argparse has already printed (2)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    logging.basicConfig(level=logging.WARNING, format="handretarget: %(levelname)s: %(name)s: %(message)s")
    before = os.environ.get(URDF_DIR_VAR)
    if args.urdf_dir:
        os.environ[URDF_DIR_VAR] = str(Path(args.urdf_dir).expanduser().resolve())  # child processes see it too
    try:
        return args.run(args)
    except (RetargetError, OSError) as exc:  # bad input, bad config, a file that cannot be written
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    finally:  # main() called in-process (the tests, examples) leaves the environment as it found it
        if before is None:
            os.environ.pop(URDF_DIR_VAR, None)
        else:
            os.environ[URDF_DIR_VAR] = before


if __name__ == "__main__":
    sys.exit(main())
