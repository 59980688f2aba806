"""``handretarget calibrate ARCS.npz``: the exoskeleton's calibration sweeps → each tracked finger's base frame,
length and phalanges, with the fit's quality, as JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from handretarget.cli.io import load_npz
from handretarget.human.exoskeleton.calibration import TRACKED, calibrate


def add_parser(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="exoskeleton calibration: arc-fit each finger's sweep → base frames and phalanges (JSON)",
        description="ARCS.npz holds one sweep per tracked finger, arrays "
        f"{', '.join(TRACKED)}: (N, 3) fingertip positions (m, the exoskeleton's frame) or (N, 4, 4) poses, in "
        "time order, the finger kept straight and flexed about its base. Prints the calibration as JSON (each "
        "finger's base position, length, phalanges, T_W_B and fit quality); warnings go to stderr as well.",
    )
    p.add_argument("arcs", metavar="ARCS.npz")
    p.add_argument("-o", "--output", metavar="CAL.json", help="also write the calibration to this file")
    p.add_argument("--operator", default="", help="who was calibrated (stored with the calibration)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    arcs = load_npz(Path(args.arcs))
    cal = calibrate(arcs, operator=args.operator)
    text = json.dumps(cal.to_json(), indent=1)
    for finger in cal.fingers.values():
        for warning in finger.warnings:
            print(f"handretarget: warning: {warning}", file=sys.stderr)
    if args.output:
        Path(args.output).write_text(text + "\n")
    print(text)
    return 0
