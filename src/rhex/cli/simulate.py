"""``rhex simulate``: run a controller on the sagittal or 3D model and write its log, record and figures."""

from __future__ import annotations

import argparse
import math

from rhex.cli.common import (exit_status, add_model_option, add_run_options, check_out_dir, check_positive,
                             keep_interrupted, params_from_args, progress_bar)
from rhex.cli.output import dumps_json, format_table
from rhex.control import HoldPosture
from rhex.errors import InputError
from rhex.experiments import figures
from rhex.experiments.summary import run_summary
from rhex.simulation import Simulation
from rhex.simulation.record import write_run

CONTROLLERS = {"stand": "hold every hip at --leg-angle (PD servo)"}
MAX_DURATION_S = 3600.0


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "simulate", help="run a controller and write timeseries.csv, run.json and figures",
        description="Run a controller on the RHex model at 1 kHz and write timeseries.csv, run.json (parameters, "
                    "seed, versions, git revision, summary) and PNG figures to --out.")
    add_model_option(parser)
    parser.add_argument("--controller", choices=sorted(CONTROLLERS), default="stand",
                        help="; ".join(f"{k}: {v}" for k, v in CONTROLLERS.items()))
    parser.add_argument("--duration", type=float, default=5.0, metavar="S", help="simulated time, s (default 5)")
    parser.add_argument("--leg-angle", type=float, default=0.0, metavar="DEG",
                        help="stand: hip angle to hold, degrees from straight down (default 0)")
    add_run_options(parser, default_out="runs/simulate")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    check_positive("--duration", args.duration, maximum=MAX_DURATION_S, unit="s")
    if not (math.isfinite(args.leg_angle) and abs(args.leg_angle) <= 60):
        raise InputError(f"--leg-angle = {args.leg_angle} deg is out of range; allowed: -60 to 60 deg")
    out = check_out_dir(args.out)

    sim = Simulation(params, args.model, seed=args.seed)
    controller = HoldPosture(math.radians(args.leg_angle))
    out.start()
    record = {"controller": args.controller, "duration_s": args.duration, "leg_angle_deg": args.leg_angle}
    with progress_bar(args.duration, "simulate", "s") as bar:
        log = keep_interrupted(lambda: sim.run(controller, args.duration, progress=lambda t: bar.update(t - bar.n)),
                               lambda partial: write_run(args.out, partial, params, seed=args.seed, summary=None,
                                                         **record), args.out)
    summary = run_summary(log)
    write_run(args.out, log, params, seed=args.seed, summary=summary, **record)
    figures.body_motion(log, args.out / "body_motion.png")
    figures.leg_angles(log, args.out / "leg_angles.png")
    figures.electrical(log, args.out / "electrical.png")

    if args.json:
        print(dumps_json(summary))
    else:
        rows = [{"quantity": k, "value": v} for k, v in summary.items()]
        print(format_table(rows, ["quantity", "value"], title=f"rhex simulate: {args.model} model, {args.controller} controller"))
        print(f"wrote {args.out}/timeseries.csv, run.json and 3 figures")
    return exit_status(log, args.out)
