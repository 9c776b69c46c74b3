"""``rhex drop-test``: the stance-time drop test of Table 8."""

from __future__ import annotations

import argparse
import math

from rhex.cli.common import (add_legs_option, add_model_option, add_run_options,
                             check_out_dir, params_from_args, progress_bar)
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.errors import InputError
from rhex.experiments.drop_test import DropSettings, drop_test
from rhex.files import write_text

COLUMNS = ["drop", "height_m", "pitch_deg", "touchdown_ms", "liftoff_ms", "stance_time_ms", "damped_model_ms"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "drop-test", help="drop the robot with legs held still and measure the stance time (Table 8)",
        description="Drop the robot flat from --height with its hips held at --leg-angle and measure the stance "
                    "time from the toes' contact (Table 8). Compares with Eq. 20 and the damped spring-mass model.")
    parser.add_argument("--drops", type=int, default=10, help="number of drops (default 10, as Table 8)")
    parser.add_argument("--height", type=float, default=25.0, metavar="CM",
                        help="release height of the toes above the floor, cm (default 25)")
    parser.add_argument("--height-spread", type=float, default=5.0, metavar="CM",
                        help="uniform +- variation of the height between drops, cm (default 5)")
    parser.add_argument("--leg-angle", type=float, default=None, metavar="DEG",
                        help="hip angle held, degrees (default 0; --controller hold only)")
    add_model_option(parser)
    parser.add_argument("--controller", choices=("hold", "pronk"), default="hold",
                        help="hold: hips held at --leg-angle (Table 8); pronk: the pronking controller lands and "
                             "protracts (legs at the Table 7 touchdown angles)")
    add_legs_option(parser)
    add_run_options(parser, default_out="runs/drop-test")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    if not 1 <= args.drops <= 1000:
        raise InputError(f"--drops = {args.drops} is out of range; allowed: 1 to 1000")
    if not (math.isfinite(args.height) and 1.0 <= args.height <= 100.0):
        raise InputError(f"--height = {args.height} cm is out of range; allowed: 1 to 100 cm")
    if not (math.isfinite(args.height_spread) and 0.0 <= args.height_spread < args.height):
        raise InputError(f"--height-spread = {args.height_spread} cm is out of range; allowed: 0 to below --height")
    if args.leg_angle is not None and args.controller != "hold":
        raise InputError("--leg-angle is for --controller hold; the pronking controller lands at the Table 7 "
                         "touchdown angles")
    leg_angle = 0.0 if args.leg_angle is None else args.leg_angle
    if not (math.isfinite(leg_angle) and abs(leg_angle) <= 30):
        raise InputError(f"--leg-angle = {leg_angle} deg is out of range; allowed: -30 to 30 deg")
    out = check_out_dir(args.out)
    settings = DropSettings(drops=args.drops, height=args.height / 100, height_spread=args.height_spread / 100,
                            leg_angle=math.radians(leg_angle), seed=args.seed)
    out.start()
    with progress_bar(args.drops, "drops", "drop") as bar:
        result = drop_test(params, settings, kind=args.model, controller=args.controller,
                           progress=lambda i: bar.update(1))
    write_csv(args.out / "drop_test.csv", result["drops"], COLUMNS)
    write_text(args.out / "drop_test.json", dumps_json(result) + "\n")
    if args.json:
        print(dumps_json(result))
        return 0
    print(format_table(result["drops"], COLUMNS, title="Drop test (Table 8): stance time from toe contact"))
    s = result["stance_time_ms"]
    print(f"stance time {s['mean']:.1f} +- {s['std']:.1f} ms (std); Eq. 20 pi*sqrt(m/k) = {result['eq20_ms']:.1f} ms; "
          + (f"damped spring-mass with gravity = {result['damped_model_ms']['mean']:.1f} ms; "
             if result["damped_model_ms"]["mean"] is not None else "damped spring-mass: radial legs only; ")
          + f"Table 8: {result['table8_ms']['mean']:.1f} +- {result['table8_ms']['std']:.1f} ms")
    return 0
