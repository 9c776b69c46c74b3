"""``rhex return-map``: one pronking stance from a chosen touchdown, per leg damping and spring tilt: does it
give back its hop?"""

from __future__ import annotations

import argparse
import dataclasses
import math

from rhex.cli.common import (add_legs_option, add_model_option, add_run_options,
                             check_out_dir, params_from_args, progress_bar)
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.errors import InputError
from rhex.experiments.return_map import LIFTOFF, OUTCOMES, restitution_figure, return_map
from rhex.files import write_text
from rhex.params import TABLE9_LEG_DAMPING, LegParams

COLUMNS = ["forward_speed_mps", "compliance_angle_deg", "damping_nspm", "damping_ratio", "touchdown_vz_mps",
           "outcome", "liftoff_vx_mps", "liftoff_vz_mps", "liftoff_pitch_deg", "stance_time_ms", "restitution",
           "passive_restitution"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "return-map", help="one pronking stance from a chosen touchdown per leg damping and spring tilt: "
                           "liftoff state and vertical restitution",
        description="Land the robot level at --forward-speed and --vertical-speed with its legs at the Table 7 "
                    "touchdown angles under the pronking controller and run one stance, once per --damping value "
                    "(N*s/m per leg; default: Table 9's 16.28 read per leg, per leg pair and for the six legs "
                    "together, and the parameters' own) and --compliance-angle (deg; default: the radial leg and "
                    "the parameters' tilt); each replaces the parameters' value for its stance. "
                    "A sustained pronk needs a vertical restitution (liftoff over touchdown speed) of 1 and the "
                    "forward speed kept; the passive radial spring-mass rebound is shown beside it. Each stance's "
                    "outcome is 'liftoff' or names how the hop died instead ("
                    + "; ".join(f"'{o}'" for o in OUTCOMES if o != LIFTOFF)
                    + "); only a liftoff has liftoff speeds and a restitution.")
    parser.add_argument("--forward-speed", type=float, action="append", metavar="M/S",
                        help="forward speed at touchdown, m/s (default 1.0; repeatable)")
    parser.add_argument("--vertical-speed", type=float, default=-0.6, metavar="M/S",
                        help="vertical speed at touchdown, m/s, negative (default -0.6, Fig. 45's -0.57)")
    parser.add_argument("--damping", type=float, action="append", metavar="NS/M",
                        help="leg damping per leg, N*s/m (repeatable; default 16.28, 8.14, 2.71 and the parameters')")
    parser.add_argument("--compliance-angle", type=float, action="append", metavar="DEG",
                        help="tilt of the leg spring's axis, deg (repeatable; default 0 and the parameters')")
    add_model_option(parser)
    add_legs_option(parser)
    add_run_options(parser, default_out="runs/return-map")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    speeds = args.forward_speed or [1.0]
    dampings = args.damping or sorted({TABLE9_LEG_DAMPING, TABLE9_LEG_DAMPING / 2, TABLE9_LEG_DAMPING / 6,
                                        params.leg.damping}, reverse=True)
    tilts_deg = args.compliance_angle or sorted({0.0, math.degrees(params.leg.compliance_angle)})
    for v in speeds:
        if not (math.isfinite(v) and 0.0 <= v <= 2.0):
            raise InputError(f"--forward-speed = {v} m/s is out of range; allowed: 0 to 2 m/s")
    if not (math.isfinite(args.vertical_speed) and -2.0 <= args.vertical_speed < -0.05):
        raise InputError(f"--vertical-speed = {args.vertical_speed} m/s is out of range; allowed: -2 to -0.05 m/s")
    for c in dampings:
        if not (math.isfinite(c) and c > 0):
            raise InputError(f"--damping = {c} N*s/m is out of range; allowed: > 0 N*s/m")
    limit = math.degrees(next(f.metadata["high"] for f in dataclasses.fields(LegParams) if f.name == "compliance_angle"))
    for tilt in tilts_deg:
        if not (math.isfinite(tilt) and abs(tilt) <= limit):
            raise InputError(f"--compliance-angle = {tilt} deg is out of range; allowed: -{limit:.4g} to {limit:.4g} deg")
    out = check_out_dir(args.out)
    out.start()
    with progress_bar(len(speeds) * len(tilts_deg) * len(dampings), "stances", "stance") as bar:
        result = return_map(params, dampings, tilts=[math.radians(t) for t in tilts_deg], forward_speeds=speeds,
                            vertical_speed=args.vertical_speed, kind=args.model, progress=lambda i: bar.update(1))
    write_csv(args.out / "return_map.csv", result["rows"], COLUMNS)
    write_text(args.out / "return_map.json", dumps_json(result) + "\n")
    restitution_figure(result, args.out / "restitution.png")
    if args.json:
        print(dumps_json(result))
        return 0
    print(format_table(result["rows"], COLUMNS,
                       title=f"Return map: one pronking stance from touchdown at vz = {args.vertical_speed:g} m/s "
                             "(restitution = liftoff vz / -touchdown vz; 1 sustains the hop)"))
    for outcome in sorted({r["outcome"] for r in result["rows"]} - {LIFTOFF}, key=list(OUTCOMES).index):
        print(f"{outcome}: {OUTCOMES[outcome]} (no liftoff state or restitution: -)")
    print(f"wrote {args.out}/return_map.csv, return_map.json and restitution.png")
    return 0
