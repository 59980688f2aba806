"""``handretarget exo CAL.json``: the exoskeleton's UDP relay — frames in, the operator's joint angles out; and
``handretarget exo --record ARCS.npz``: record a calibration motion from the same frames."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Literal

import numpy as np

from handretarget.cli.options import host_port
from handretarget.errors import InvalidInput


def add_parser(sub) -> None:
    p = sub.add_parser(
        "exo",
        help="exoskeleton UDP relay: fingertip-pose frames in, the operator's 20 joint angles out",
        description="Listens for exoskeleton frames (thumb, index, middle fingertip poses; JSON or the binary "
        "HREX layout of docs/exoskeleton.md) and sends the reconstructed joint angles, the latest at a steady "
        "rate, to --udp (JSON or the binary HRJQ layout). CAL.json: a calibration from 'handretarget calibrate'. "
        "Runs until interrupted, or for --seconds; prints what it relayed as JSON at the end. With --record "
        "instead of CAL.json it records the frames (the calibration motion) and writes ARCS.npz for "
        "'handretarget calibrate'.",
    )
    p.add_argument("calibration", metavar="CAL.json", nargs="?")
    p.add_argument("--record", metavar="ARCS.npz", help="record a calibration motion instead of relaying")
    p.add_argument("--listen", type=host_port, default=("127.0.0.1", 9871), help="HOST:PORT (default 127.0.0.1:9871)")
    p.add_argument("--udp", type=host_port, default=("127.0.0.1", 9870), help="HOST:PORT (default 127.0.0.1:9870)")
    p.add_argument("--rate", type=float, default=200.0, help="send rate, Hz (default 200)")
    p.add_argument("--format", choices=("json", "binary"), default="json", help="output layout (default json)")
    p.add_argument("--config", help="send this robot config's joint commands instead of the operator's joint angles "
                   "(e.g. allegro_right_hybrid; any mapper)")
    p.add_argument("--seconds", type=float, help="stop after this long (default: run until interrupted)")
    p.set_defaults(run=run)


def _wait(seconds: float | None) -> None:
    try:
        if seconds is None:
            while True:
                time.sleep(3600)
        time.sleep(max(0.0, seconds))
    except KeyboardInterrupt:
        pass


def run(args: argparse.Namespace) -> int:
    from handretarget.human.exoskeleton.calibration import Calibration
    from handretarget.human.exoskeleton.reconstruct import Reconstructor
    from handretarget.retarget.mappers import load_mapper
    from handretarget.teleop.exo_relay import SweepRecorder, UdpRelay

    if (args.calibration is None) == (args.record is None):
        raise InvalidInput("exo: give either CAL.json (relay) or --record ARCS.npz (record a calibration motion)")
    if args.record is not None:
        with SweepRecorder(args.listen) as recorder:
            host, port = recorder.address
            print(f"handretarget exo: recording on {host}:{port}", file=sys.stderr, flush=True)
            _wait(args.seconds)
        if not recorder.frames:
            raise InvalidInput("exo --record: no frame arrived; nothing written")
        np.savez(args.record, **recorder.arcs())
        print(json.dumps({"received": recorder.received, "dropped": recorder.dropped, "wrote": args.record}))
        return 0
    try:
        data = json.loads(Path(args.calibration).read_text())
    except (OSError, ValueError) as exc:
        raise InvalidInput(f"{args.calibration}: not a readable calibration ({exc})") from None
    mapper = None if args.config is None else load_mapper(args.config)
    side: Literal["right", "left"] = "right" if mapper is None else mapper.config.hand
    reconstructor = Reconstructor(Calibration.from_json(data), side=side)
    with UdpRelay(reconstructor, args.listen, args.udp, args.rate, args.format, mapper) as relay:
        host, port = relay.address
        print(f"handretarget exo: listening on {host}:{port}, sending to {args.udp[0]}:{args.udp[1]}",
              file=sys.stderr, flush=True)  # fmt: skip
        _wait(args.seconds)
    print(json.dumps({"received": relay.received, "dropped": relay.dropped}))
    return 0
