"""``handretarget experiments grasp`` (the grasp suite on the simulated Allegro, as a table like Table 3),
``handretarget experiments delay`` (grasp and lift over a delayed link, direct against predictive display) and
``handretarget experiments reconstruction`` (exoskeleton joint reconstruction: arc fitting against the manual
baseline), ``handretarget experiments tapping`` (thumb taps on a held panel) and ``handretarget experiments
bottle_cap`` (unscrewing a cap), both through the joint, Cartesian and hybrid mappings from the exoskeleton
(``handretarget.experiments.mappings``)."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from handretarget.cli.options import add_trials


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
    add_trials(g, "trials per object")
    g.add_argument("--objects", help="comma-separated subset (default: all eight)")
    g.add_argument(
        "--urdf",
        metavar="PATH",
        help="another URDF of the same hand (its joint and link names) in place of the config's; default: the "
        "project's generated Allegro",
    )
    g.add_argument("--json", action="store_true", help="print every trial and the rows as JSON instead")
    g.add_argument("--markdown", action="store_true", help="the table, then each object's failed seeds")
    g.set_defaults(run=run_grasp)
    d = which.add_parser(
        "delay",
        help="grasp and lift over a delayed link: direct (delayed feedback) against the predictive display",
        description="Each trial: a simulated operator closes the three-finger hand (five-to-three mapper) on a ball "
        "and lifts it, through a link delayed by 3 s + jitter (seeded), either on the delayed feedback (move and "
        "wait) or on the predictive display (a local simulation, the remote ball's place off by N(0, 5 mm)). "
        "Success: the remote ball stays ≥ 5 cm up for 2 s. Trials use seeds SEED … SEED+N−1.",
    )
    add_trials(d, "trials per mode")
    d.add_argument("--json", action="store_true", help="print every trial and the rows as JSON instead")
    d.set_defaults(run=run_delay)
    r = which.add_parser(
        "reconstruction",
        help="exoskeleton joint reconstruction: arc-fitting calibration against manually measured bases",
        description="Each trial: a simulated operator (hand size, phalanx proportions ±10 %, misplaced finger "
        "bases, distal coupling off by up to 20 %, all seeded) sweeps each tracked finger for calibration, then "
        "moves at random; the measured fingertip poses are reconstructed with the arc-fitting calibration and "
        "with the nominal mounting and hand. Prints RMS and max error per joint, then how the RMS moves with "
        "the sweep's arc and the noise. Trials use seeds SEED … SEED+N−1.",
    )
    add_trials(r, "simulated operators")
    r.add_argument("--span", type=float, default=90.0, help="calibration sweep, degrees (default 90)")
    r.add_argument("--noise-mm", type=float, default=0.5, help="position noise σ per axis, mm (default 0.5)")
    r.add_argument("--noise-deg", type=float, default=0.5, help="rotation noise σ, degrees (default 0.5)")
    r.add_argument("--no-sweeps", action="store_true", help="only the main table, not the span and noise sweeps")
    r.set_defaults(run=run_reconstruction)
    t = which.add_parser(
        "tapping",
        help="thumb taps on a held panel through the joint, Cartesian and hybrid mappings (exoskeleton)",
        description="Each trial: a simulated operator wearing the exoskeleton (hand, misplaced bases, noise, "
        "pace and misjudged directions, all seeded; calibrated by the arc fit) holds the index and middle in a "
        "grasp and taps with the robot thumb three points on a line and one off it, servoing by eye to each until "
        "the error they see is within 3 mm or 5 s pass. Kinematic: no physics. Prints, per mapping, the thumb "
        "tip's mean error at the tap per target, the mean time per tap and the taps within 3 mm. Trials use "
        "seeds SEED … SEED+N−1, the same operators for every mapping.",
    )
    add_trials(t, "simulated operators")
    t.add_argument("--json", action="store_true", help="print the rows as JSON instead")
    t.add_argument("--plots", metavar="DIR", help="write the first trial's trajectories per mapping as PNGs here")
    t.set_defaults(run=run_tapping)
    b = which.add_parser(
        "bottle_cap",
        help="unscrew a bottle cap with thumb, index and middle through the joint, Cartesian and hybrid mappings",
        description="Each trial: a simulated operator wearing the exoskeleton (seeded as for tapping) unscrews a "
        "cap on a fixed bottle with the simulated Allegro on a moving base, by finger gaiting. Success: the cap "
        "turned 360° within the time limit. Prints, per mapping, successes, the mean time of the successful "
        "trials and the mean turn, beside the exoskeleton paper's figures (7 volunteers). Trials use seeds "
        "SEED … SEED+N−1.",
    )
    add_trials(b, "simulated operators")
    b.add_argument("--json", action="store_true", help="print the rows as JSON instead")
    b.add_argument("--plots", metavar="DIR", help="write the first trial's trajectories per mapping as PNGs here")
    b.set_defaults(run=run_bottle_cap)


def _objects(text: str | None) -> list[str]:
    from handretarget.errors import InvalidInput
    from handretarget.experiments.grasp import PAPER_SUCCESS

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


def format_failures(rows, results) -> str:
    """Each object's failed seeds, in the table's order (what to rerun, ``--objects NAME --seed S --trials 1``,
    or trace), the total, and the objects below the paper's rate."""
    lines = ["Failed trials, by seed:", ""]
    held = []
    for row in rows:
        seeds = [str(r.seed) for r in results if r.object == row.object and not r.success]
        name = row.object.replace("_", " ")
        if seeds:
            lines.append(f"- {name}: {', '.join(seeds)} ({len(seeds)} of {row.trials})")
        else:
            held.append(name)
    if held:
        lines.append(f"- no failure: {', '.join(held)}")
    wins, trials = sum(r.success for r in results), len(results)
    paper = np.mean([row.paper_success_pct for row in rows])
    lines += ["", f"All objects: {wins}/{trials} ({100 * wins / trials:.0f} %); the paper's mean {paper:.0f} %."]
    below = [row.object.replace("_", " ") for row in rows if row.success_pct < row.paper_success_pct]
    lines.append(f"Below the paper's rate: {', '.join(below) or 'none'}.")
    return "\n".join(lines)


def run_grasp(args: argparse.Namespace) -> int:
    objects = _objects(args.objects)
    from tqdm import tqdm

    from handretarget.experiments.grasp import GraspSuite, summarise  # pybullet prints a banner on import

    suite = GraspSuite.load(urdf=args.urdf)
    jobs = [(name, args.seed + k) for name in objects for k in range(args.trials)]
    results = [suite.run_trial(name, seed) for name, seed in tqdm(jobs, desc="grasp", unit="trial", file=sys.stderr)]
    rows = summarise(results)
    if args.json:
        print(json.dumps({"trials": [vars(r) for r in results], "rows": [vars(r) for r in rows]}))
    elif args.markdown:
        print(f"{format_table(rows)}\n\n{format_failures(rows, results)}")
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

    from handretarget.experiments.delay import MODES, run_delay_trial, summarise_delay  # pybullet prints a banner
    from handretarget.retarget.mappers import load_mapper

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


def run_reconstruction(args: argparse.Namespace) -> int:
    from handretarget.errors import InvalidInput
    from handretarget.experiments.reconstruction import JOINTS, METHODS, Condition, max_deg, rms_deg, run

    if not (0 < args.span <= 180) or args.noise_mm < 0 or args.noise_deg < 0:
        raise InvalidInput("--span must lie in (0, 180] degrees and the noises must be ≥ 0")
    base = Condition(args.span, args.noise_mm, args.noise_deg)
    errors = run(args.trials, base, args.seed)
    rms = {m: rms_deg(e) for m, e in errors.items()}
    worst = {m: max_deg(e) for m, e in errors.items()}
    lines = [
        f"{args.trials} operators × {base.frames} frames; sweep {args.span:g}°, noise {args.noise_mm:g} mm, "
        f"{args.noise_deg:g}°; errors in degrees",
        "",
        "| joint | arc RMS | arc max | arc, closed-form IK RMS | manual RMS | manual max |",
        "|---|---|---|---|---|---|",
    ]
    for j, name in enumerate(JOINTS):
        lines.append(
            f"| {name} | {rms['arc'][j]:.2f} | {worst['arc'][j]:.1f} | {rms['arc_closed_form'][j]:.2f} | "
            f"{rms['manual'][j]:.2f} | {worst['manual'][j]:.1f} |"
        )
    if not args.no_sweeps:
        key = [JOINTS.index(n) for n in ("index_mcp", "index_pip", "middle_mcp", "middle_pip")]
        lines += ["", "RMS of index and middle MCP and PIP (degrees):", ""]
        lines += ["| sweep (°) | noise (mm, °) | arc | arc, closed-form IK | manual |", "|---|---|---|---|---|"]
        cases = [Condition(s, args.noise_mm, args.noise_deg) for s in (30.0, 60.0, 90.0, 120.0)]
        cases += [Condition(args.span, n, n) for n in (0.0, 0.25, 1.0, 2.0)]
        for c in cases:
            e = run(args.trials, c, args.seed)
            arc, closed, manual = (float(np.sqrt((rms_deg(e[m])[key] ** 2).mean())) for m in METHODS)
            lines.append(f"| {c.span_deg:g} | {c.noise_mm:g} | {arc:.2f} | {closed:.2f} | {manual:.2f} |")
    print("\n".join(lines))
    return 0


def format_tapping_table(rows) -> str:
    from handretarget.experiments.tapping import TARGETS, TOLERANCE_M

    targets = " | ".join(f"{t.replace('_', ' ')} (mm)" for t in TARGETS)
    lines = [
        f"| mapping | {targets} | mean time (s) | within {TOLERANCE_M * 1e3:g} mm |",
        "|---|" + "---|" * (len(TARGETS) + 2),
    ]
    for r in rows:
        errors = " | ".join(f"{e:.1f}" for e in r.error_mm)
        lines.append(
            f"| {r.mapping} | {errors} | {r.time_s:.2f} | {100 * r.within / r.taps:.0f} % ({r.within}/{r.taps}) |"
        )
    return "\n".join(lines)


def _run_exo_experiment(args: argparse.Namespace, module, plot, table) -> int:
    """The tapping and bottle-cap commands: ``module``'s rows (its ``run``), the first trial's plots per mapping
    (its ``trajectory``, through ``plot``), then the table or JSON."""
    rows = module.run(args.trials, args.seed)
    if args.plots:
        for mapping in module.MAPPINGS:
            for path in plot(args.plots, module.trajectory(args.seed, mapping)):
                print(f"wrote {path}", file=sys.stderr)
    print(json.dumps({"rows": [vars(r) for r in rows]}) if args.json else table(rows))
    return 0


def run_tapping(args: argparse.Namespace) -> int:
    from handretarget.experiments import tapping
    from handretarget.experiments.tapping_plots import plot_tapping

    return _run_exo_experiment(args, tapping, plot_tapping, format_tapping_table)


def run_bottle_cap(args: argparse.Namespace) -> int:
    from handretarget.experiments import bottle_cap  # pybullet prints a banner on import
    from handretarget.experiments.bottle_cap_plots import plot_bottle_cap

    return _run_exo_experiment(args, bottle_cap, plot_bottle_cap, bottle_cap.format_table)
