"""``rhex slip``: the SLIP model's predictions (§4.1-4.2, Eq. 20-23) for the robot's parameters."""

from __future__ import annotations

import argparse
import math

from rhex.cli.common import add_param_options, params_from_args
from rhex.cli.output import dumps_json, format_table
from rhex.errors import InputError
from rhex.model import slip


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "slip", help="SLIP-model predictions: stance and flight time, touchdown angle, top speed (Eq. 20-23)",
        description="Predictions of the spring-loaded inverted pendulum model of §4.1-4.2 for the robot's "
                    "parameters: stance time (Eq. 20), touchdown angle for a symmetric stance (Eq. 21), top speed "
                    "for the largest usable touchdown angle (Eq. 22) and flight time (Eq. 23).")
    add_param_options(parser)
    parser.add_argument("--speed", type=float, default=1.0, metavar="M/S", help="forward speed for Eq. 21, m/s (default 1.0)")
    parser.add_argument("--max-touchdown-angle", type=float, default=25.0, metavar="DEG",
                        help="largest usable touchdown angle for Eq. 22, degrees (default 25, §4.1)")
    parser.add_argument("--apex-height", type=float, default=1.2, metavar="CM",
                        help="flight apex height above touchdown for Eq. 23, cm (default 1.2)")
    parser.add_argument("--json", action="store_true", help="print the predictions as JSON")
    parser.set_defaults(func=run)


def predictions(params, *, speed: float, max_touchdown_angle: float, apex_height: float) -> dict:
    """The SLIP predictions (SI inputs; angles out in degrees, times in ms)."""
    k_total = params.total_stiffness
    stance = slip.stance_time(params.total_mass, k_total)
    try:
        touchdown = math.degrees(slip.touchdown_angle(speed, stance, params.leg.length))
    except ValueError as exc:
        raise InputError(f"--speed = {speed} m/s: {exc}") from None
    return {
        "mass_kg": params.total_mass, "total_stiffness_n_per_m": k_total, "leg_length_m": params.leg.length,
        "stance_time_ms": stance * 1e3,
        "speed_mps": speed, "touchdown_angle_deg": touchdown, "stance_sweep_deg": 2 * touchdown,
        "max_touchdown_angle_deg": math.degrees(max_touchdown_angle),
        "top_speed_mps": slip.top_speed(max_touchdown_angle, stance, params.leg.length),
        "apex_height_m": apex_height, "flight_time_ms": slip.flight_time(apex_height, params.sim.gravity) * 1e3,
    }


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    if not (math.isfinite(args.speed) and 0 <= args.speed <= 10):
        raise InputError(f"--speed = {args.speed} m/s is out of range; allowed: 0 to 10 m/s")
    if not (math.isfinite(args.max_touchdown_angle) and 0 < args.max_touchdown_angle < 90):
        raise InputError(f"--max-touchdown-angle = {args.max_touchdown_angle} deg is out of range; allowed: 0 to 90 deg")
    if not (math.isfinite(args.apex_height) and 0 <= args.apex_height <= 100):
        raise InputError(f"--apex-height = {args.apex_height} cm is out of range; allowed: 0 to 100 cm")
    result = predictions(params, speed=args.speed, max_touchdown_angle=math.radians(args.max_touchdown_angle),
                         apex_height=args.apex_height / 100)
    if args.json:
        print(dumps_json(result))
        return 0
    rows = [
        {"quantity": "stance time, Eq. 20", "value": result["stance_time_ms"], "unit": "ms"},
        {"quantity": f"touchdown angle at {args.speed:g} m/s, Eq. 21", "value": result["touchdown_angle_deg"], "unit": "deg"},
        {"quantity": f"top speed at {args.max_touchdown_angle:g} deg, Eq. 22", "value": result["top_speed_mps"], "unit": "m/s"},
        {"quantity": f"flight time from {args.apex_height:g} cm apex, Eq. 23", "value": result["flight_time_ms"], "unit": "ms"},
    ]
    print(format_table(rows, ["quantity", "value", "unit"],
                       title=f"SLIP model (m = {params.total_mass:.3f} kg, k = 6 x {params.leg.stiffness:g} N/m)"))
    return 0
