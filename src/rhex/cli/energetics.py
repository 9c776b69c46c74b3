"""``rhex energetics``: specific resistance against speed for walking and pronking (§4.8, Fig. 44)."""

from __future__ import annotations

import argparse
import math

from rhex.cli.common import (add_legs_option, add_run_options, check_out_dir, progress_bar,
                             walk_and_pronk_params)
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.errors import InputError
from rhex.experiments.energetics import PRONK_ANGLE_SHIFTS, WALK_PERIODS, energetics, energetics_figure
from rhex.files import write_text

COLUMNS = ["gait", "parameters", "speed_mps", "power_w", "specific_resistance", "failure"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "energetics", help="specific resistance against speed, walking and pronking (Fig. 44)",
        description="Walk (tripod, several periods) and pronk (Table 7 and touchdown-angle variants) in the 3D model "
                    "on the ground.surface floor (default linoleum); table, CSV, JSON and a PNG of specific resistance against speed (§4.8, Fig. 44).")
    parser.add_argument("--duration", type=float, default=8.0, metavar="S", help="simulated time per gait, s (default 8)")
    parser.add_argument("--settle", type=float, default=2.0, metavar="S",
                        help="measure from this long after the start, s (default 2)")
    add_legs_option(parser, help="leg set of the pronking points (default four-bar, RHex's pronking legs, ch. 6); "
                                   "the walking points use the radial legs")
    add_run_options(parser, default_out="runs/energetics")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params, pronk_params = walk_and_pronk_params(args)
    if not (math.isfinite(args.duration) and 1.5 < args.duration <= 600.0):
        raise InputError(f"--duration = {args.duration} s is out of range; allowed: above 1.5 s (0.5 s settling "
                         "and 1 s measured), at most 600 s")
    if not (math.isfinite(args.settle) and 0.5 <= args.settle < args.duration - 1.0):
        raise InputError(f"--settle = {args.settle} s is out of range; allowed: 0.5 s to 1 s less than --duration")
    out = check_out_dir(args.out)
    out.start()
    total = len(WALK_PERIODS) + 1 + len(PRONK_ANGLE_SHIFTS)
    with progress_bar(total, "energetics", "gait") as bar:
        result = energetics(params, pronk_params=pronk_params, duration=args.duration, settle=args.settle, seed=args.seed,
                            progress=lambda i: bar.update(1))
    write_csv(args.out / "energetics.csv", result["points"], COLUMNS)
    write_text(args.out / "energetics.json", dumps_json(result) + "\n")
    energetics_figure(result, args.out / "energetics.png")
    if args.json:
        print(dumps_json(result))
        return 0
    print(format_table(result["points"], COLUMNS, title=f"Specific resistance against speed, 3D model, {params.ground.surface} (Fig. 44)"))
    print(f"lowest ε: walking {result['lowest_walking_epsilon']:.2f}, pronking {result['lowest_pronking_epsilon']:.2f} "
          f"(thesis: pronking {result['thesis']['pronking_epsilon']}, cheaper than walking)")
    return 0
