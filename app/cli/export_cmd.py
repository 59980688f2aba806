"""``handretarget export RECORDING --format lerobot|hdf5 -o DIR``: a recording's closed episodes as a training
dataset (``handretarget.export``).

RECORDING is a recording's directory, ``<root>/<id>`` (what ``handretarget record -o ROOT`` and the server's
data directory hold), or ``--store ROOT --id ID``. Either way it is opened through ``RecordingStore(root)``,
which checks the id (32 hex digits: no ``..``, no separator) and recovers what a dead writer left open, so a
path and an id name exactly the same recordings.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from handretarget.cli.options import positive_int
from handretarget.errors import InvalidInput
from handretarget.export import FORMATS, export_recording
from handretarget.record import RecordingStore


def add_parser(sub) -> None:
    p = sub.add_parser(
        "export",
        help="export a recording's closed episodes as a LeRobot v3.0 dataset or ACT-style HDF5 files",
        description="Frames without a command are left out. Prints a summary as JSON on stdout.",
    )
    p.add_argument("recording", nargs="?", metavar="RECORDING", help="a recording directory, <root>/<id>")
    p.add_argument("--store", metavar="ROOT", help="a recordings directory (with --id, instead of RECORDING)")
    p.add_argument("--id", dest="recording_id", metavar="ID", help="the recording's id in --store")
    p.add_argument("--format", required=True, choices=sorted(FORMATS), help="lerobot (v3.0) or hdf5 (ACT layout)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="a new or empty directory")
    p.add_argument(
        "--episode",
        type=int,
        action="append",
        metavar="N",
        help="export episode N only (repeatable); default: every closed episode",
    )
    p.add_argument("--fps", type=positive_int, help="the dataset's frame rate (default: from the frame timestamps)")
    p.add_argument("--camera", default="camera", help="the camera's name in the dataset (default: camera)")
    p.set_defaults(run=run)


def locate(args: argparse.Namespace) -> tuple[RecordingStore, str]:
    if args.recording is not None:
        if args.store is not None or args.recording_id is not None:
            raise InvalidInput("export: give RECORDING or --store ROOT --id ID, not both")
        directory = Path(args.recording).expanduser().absolute()
        return RecordingStore(directory.parent), directory.name
    if args.store is None or args.recording_id is None:
        raise InvalidInput("export: give RECORDING (a recording directory) or --store ROOT --id ID")
    return RecordingStore(args.store), args.recording_id


def run(args: argparse.Namespace) -> int:
    store, recording_id = locate(args)
    summary = export_recording(store, recording_id, args.format, Path(args.output), episodes=args.episode,
                               fps=args.fps, camera=args.camera)  # fmt: skip
    print(json.dumps(summary))
    return 0
