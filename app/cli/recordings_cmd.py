"""``handretarget recordings DIR``: the recordings in DIR, as ``GET /v1/recordings`` lists them, on stdout."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from handretarget.errors import InvalidInput
from handretarget.record import RecordingStore
from handretarget.server.record_schemas import RecordingList, RecordingResponse


def add_parser(sub) -> None:
    p = sub.add_parser(
        "recordings",
        help="list the recordings in a directory (JSON)",
        description="Episodes left open by a writer that died are closed as recovered first.",
    )
    p.add_argument("directory", metavar="DIR", help="a recordings directory, e.g. ~/.handretarget/recordings")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    root = Path(args.directory).expanduser()
    if not root.is_dir():
        raise InvalidInput(f"{root}: no such directory")
    listed = RecordingList(recordings=[RecordingResponse.from_file(info) for info in RecordingStore(root).list()])
    print(json.dumps(listed.model_dump(mode="json")))
    return 0
