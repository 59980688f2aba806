"""``handretarget init-config URDF -o hand.yaml``: a vector config for a robot hand from its URDF
(``handretarget.robot.init_config``), and what it found, on stderr."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import yaml

from handretarget.config import URDF_DIR_PREFIX, urdf_dir_file
from handretarget.errors import RetargetError
from handretarget.robot.hand_structure import read_hand
from handretarget.robot.init_config import GeneratedConfig, init_config


def add_parser(sub) -> None:
    p = sub.add_parser(
        "init-config",
        help="write a vector config for a robot hand from its URDF",
        description="Finds the palm (the movable joints above it, a wrist or a forearm, are held), the fingers "
        "(chains from the palm to a leaf, mimic joints counted), the thumb (the finger opposing the others), names "
        "the others by their order across the palm, estimates the wrist frame from the zero pose and writes "
        "R_robot_human_rpy, beta, the vectors (wrist→tip, PIP, DIP; finger→thumb s1; finger→finger s2), keep-apart "
        "groups and pairs, q_rest, the link pairs always in contact (sampled in PyBullet) and the joint names "
        "(quoted). Prints what it found to stderr. Check it with check-config: docs/configs.md.",
    )
    p.add_argument("urdf", metavar="URDF", help="the URDF file, or ${urdf_dir}/NAME/FILE.urdf to read it from "
                   "--urdf-dir and write the config so (the shipped configs of hands whose URDF you bring)")
    p.add_argument("-o", "--output", metavar="hand.yaml", required=True)
    p.add_argument("--hand", choices=("right", "left"), default="right", help="the human hand it follows")
    p.add_argument("--name", help="the config's name (default: the URDF's file name)")
    p.set_defaults(run=run)


def _flow(value) -> str:
    """``value`` as one line of YAML."""
    text = yaml.safe_dump(value, default_flow_style=True, width=2**20, sort_keys=False)
    return text.removesuffix("\n...\n").strip()


def _lines(key, value, indent: int = 0):
    """YAML lines for ``key: value``: nested mappings as blocks, long lists one item a line, the rest inline."""
    pad = "  " * indent
    nested = isinstance(value, dict) and any(isinstance(v, (dict, list)) for v in value.values())
    if nested:
        yield f"{pad}{_flow(key)}:"
        for k, v in value.items():
            yield from _lines(k, v, indent + 1)
    elif isinstance(value, list) and value and isinstance(value[0], (dict, list)) and len(_flow(value)) > 100:
        yield f"{pad}{_flow(key)}:"
        yield from (f"{pad}  - {_flow(v)}" for v in value)
    else:
        yield f"{pad}{_flow(key)}: {_flow(value)}"


def config_yaml(generated: GeneratedConfig, header: str) -> str:
    """The config as YAML, each commented key under its comment; a vector, a list of names a line."""
    lines = [header.rstrip("\n")]
    for key, value in generated.config.items():
        if key in generated.comments:
            lines.append(f"# {generated.comments[key]}")
        lines += _lines(key, value)
    return "\n".join(lines) + "\n"


def describe(generated: GeneratedConfig) -> list[str]:
    """What init-config found, a line each: finger → its joints → its tip, the held joints, the warnings."""
    hand = generated.structure
    lines = [f"palm {hand.palm!r}, wrist link {hand.wrist_link!r}, {len(hand.joint_names)} driven joints"]
    for f in hand.fingers:
        pip, dip = f.middle_points
        points = ", ".join(f"{k} {v!r}" for k, v in (("pip", pip), ("dip", dip)) if v is not None) or "no middle point"
        lines.append(f"  {f.human or '(none)':6} → {' → '.join(f.joints)} → {f.tip!r} ({points})")
    if hand.held:
        lines.append(f"  held (between the root and the palm): {', '.join(hand.held)}")
    pairs = generated.config.get("sim", {}).get("ignore_collisions", [])
    lines.append(f"  {len(pairs)} link pair(s) always in contact, left out of the check")
    lines += [f"warning: {w}" for w in generated.warnings]
    return lines


def run(args: argparse.Namespace) -> int:
    from handretarget.sim.touching import always_touching  # pybullet prints a banner on import: only when needed

    out = Path(args.output)
    in_urdf_dir = args.urdf.startswith(URDF_DIR_PREFIX)
    urdf = urdf_dir_file(out, args.urdf[len(URDF_DIR_PREFIX) :]) if in_urdf_dir else Path(args.urdf)
    structure = read_hand(urdf, args.hand)  # refuses a URDF it cannot read before PyBullet is started
    pairs, why = [], None
    try:
        pairs = always_touching(urdf, structure.joint_names, structure.held)
    except RetargetError as exc:  # meshes missing or unreadable, a cache that cannot be written
        why = f"no always-in-contact link pairs were sampled: {exc}"
    generated = init_config(urdf, args.hand, args.name, touching=pairs)
    if why:
        generated.warnings.append(why)
    config = generated.config
    # as configs write it: beside the file, or under the URDF folder as given
    config["urdf"] = args.urdf if in_urdf_dir else os.path.relpath(config["urdf"], out.resolve().parent)
    header = (f"# Generated by handretarget init-config from {args.urdf}. Check it with handretarget check-config "
              "(docs/configs.md).\n")  # fmt: skip
    out.write_text(config_yaml(generated, header))
    for line in describe(generated):
        print(f"handretarget: {line}", file=sys.stderr)
    print(f"handretarget: wrote {out} ({len(config['vectors'])} vectors)", file=sys.stderr)
    return 0
