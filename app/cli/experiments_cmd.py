"""``handretarget experiments grasp`` (the grasp suite on the simulated Allegro, as a table like Table 3) and
``handretarget experiments delay`` (grasp and lift over a delayed link, direct against predictive display)."""

from __future__ import annotations

import argparse
import json
import sys

from app.cli.options import positive_int, seed_int


def add_parser(sub) -> None:
    p = sub.add_parser("experiments", help="reproduce the papers' experiments on the simulated hand")
    which = p.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    g = which.add_parser(
        "grasp",
        help="grasp and lift eight objects with four, three and two fingers",
        description="Each trial: a seeded human demonstration (hand size, keypoint noise, object pose error) → "
        "streaming retargeting → the simulated Allegro on a moving base. Success: the object ends ≥ 5 cm up and "
        "stays up for the last 2 s. Trials use seeds SEED … SEED+N−1, so a table is reproducible.",
    )
    g.add_argument("--trials", type=positive_int, default=20, help="trials per object (default 20)")
    g.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    g.add_argument("--objects", help="comma-separated subset (default: all eight)")
    g.add_argument("--json", action="store_true", help="print every trial and the rows as JSON instead")
    g.set_defaults(run=run_grasp)
    d = which.add_parser(
        "delay",
        help="grasp and lift over a delayed link: direct (delayed feedback) against the predictive display",
        description="Each trial: a simulated operator closes the three-finger hand (five-to-three mapper) on a ball "
        "and lifts it, through a link delayed by 3 s + jitter (seeded), either on the delayed feedback (move and "
        "wait) or on the predictive display (a local simulation, the remote ball's place off by N(0, 5 mm)). "
        "Success: the remote ball stays ≥ 5 cm up for 2 s. Trials use seeds SEED … SEED+N−1.",
    )
    d.add_argument("--trials", type=positive_int, default=20, help="trials per mode (default 20)")
    d.add_argument("--seed", type=seed_int, default=0, help="first seed (default 0)")
    d.add_argument("--json", action="store_true", help="print every trial and the rows as JSON instead")
    d.set_defaults(run=run_delay)


def _objects(text: str | None) -> list[str]:
    from app.errors import InvalidInput
    from app.experiments.grasp import PAPER_SUCCESS

    if text is None:
        return list(PAPER_SUCCESS)
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in PAPER_SUCCESS]
    if unknown or not names:
        raise InvalidInput(f"--objects: unknown {unknown or text!r}; known: {', '.join(PAPER_SUCCESS)}")
    return names


def format_table(rows) -> str:
    lines = [
        "| task | fingers | object | success | mean time (s) | paper |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        time = "—" if r.mean_time_s is None else f"{r.mean_time_s:.2f}"
        lines.append(
            f"| {r.task} | {r.fingers} | {r.object.replace('_', ' ')} | {r.success_pct:.0f} % "
            f"({r.successes}/{r.trials}) | {time} | {r.paper_success_pct} % |"
        )
    return "\n".join(lines)


def run_grasp(args: argparse.Namespace) -> int:
    objects = _objects(args.objects)
    from tqdm import tqdm

    from app.experiments.grasp import GraspSuite, summarise  # pybullet prints a banner on import

    suite = GraspSuite.load()
    jobs = [(name, args.seed + k) for name in objects for k in range(args.trials)]
    results = [suite.run_trial(name, seed) for name, seed in tqdm(jobs, desc="grasp", unit="trial", file=sys.stderr)]
    rows = summarise(results)
    if args.json:
        print(json.dumps({"trials": [vars(r) for r in results], "rows": [vars(r) for r in rows]}))
    else:
        print(format_table(rows))
    return 0


def format_delay_table(rows) -> str:
    lines = ["| mode | success | mean completion time (s) | mean locked closure |", "|---|---|---|---|"]
    for r in rows:
        time = "—" if r.mean_time_s is None else f"{r.mean_time_s:.2f}"
        lock = "—" if r.mean_locked_closure is None else f"{r.mean_locked_closure:.2f}"
        lines.append(
            f"| {r.mode} | {100 * r.successes / r.trials:.0f} % ({r.successes}/{r.trials}) | {time} | {lock} |"
        )
    return "\n".join(lines)


def run_delay(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from app.experiments.delay import MODES, run_delay_trial, summarise_delay  # pybullet prints a banner
    from app.retarget.mappers import load_mapper

    mapper = load_mapper("three_finger")
    jobs = [(mode, args.seed + k) for mode in MODES for k in range(args.trials)]
    results = [
        run_delay_trial(mapper, mode, seed) for mode, seed in tqdm(jobs, desc="delay", unit="trial", file=sys.stderr)
    ]
    rows = summarise_delay(results)
    if args.json:
        print(json.dumps({"trials": [vars(r) for r in results], "rows": [vars(r) for r in rows]}))
    else:
        print(format_delay_table(rows))
    return 0
