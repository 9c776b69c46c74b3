"""``rhex walk`` and ``rhex walk-sweep``: the tripod walk (§1.3, Fig. 3) in the 3D model, and §1.4's speed study.

Angles are degrees on the command line, in tables and on plots, and radians inside.
"""

from __future__ import annotations

import argparse
import math

from rhex.cli.common import (exit_status, add_run_options, check_out_dir, check_window, keep_interrupted,
                             params_from_args, progress_bar)
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.control.tripod import RHEXLIB_GAIT, STATES, TripodGait
from rhex.errors import InputError
from rhex.experiments import figures
from rhex.experiments.walking import WalkSettings, gait_record, speed_map, walk, walk_sweep
from rhex.files import write_text
from rhex.simulation.record import write_run

SETTLE_S = 1.0          # s after the clock starts before measuring (the first steps from standing)
MAX_DURATION_S = 3600.0
MAX_GRID = 400          # walks in one sweep
SWEEP_COLUMNS = ["period_s", "sweep_deg", "feasible", "speed_mps", "kinematic_speed_mps", "power_w",
                 "specific_resistance", "roll_range_deg", "pitch_range_deg", "min_legs_down", "min_support_margin_m",
                 "statically_stable", "note"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "walk", help="walk the alternating tripod (3D model); print speed, power, specific resistance, duty factors",
        description="Start standing, walk the alternating tripod gait (Buehler clock, §1.3, Fig. 3; RHexLib's "
                    "WalkMachine defaults unless given) and optionally stop back to standing; write timeseries.csv, "
                    "run.json and figures of the leg angles and body motion.")
    _gait_options(parser)
    parser.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time, s (default 10)")
    parser.add_argument("--start", type=float, default=0.2, metavar="S", help="start walking at this time, s (default 0.2)")
    parser.add_argument("--stop", type=float, default=None, metavar="S",
                        help="stop at the next half cycle after this time and stand, s")
    add_run_options(parser, default_out="runs/walk")
    parser.set_defaults(func=run_walk)

    sweep = subparsers.add_parser(
        "walk-sweep", help="walk a grid of periods x stance sweeps; find the fastest statically stable walk (§1.4)",
        description="Walk every (period, sweep) pair at one duty factor and offset; report speed, power, specific "
                    "resistance, attitude and static stability (support polygon), and the fastest statically stable "
                    "walk beside §1.4's ~0.7 m/s. Pairs the hips cannot turn at their rated speed are listed as "
                    "infeasible.")
    sweep.add_argument("--periods", default="0.35,0.4,0.45,0.5,0.55,0.6", metavar="S,S,...",
                       help="clock periods, s, comma-separated (default 0.35,0.4,0.45,0.5,0.55,0.6)")
    sweep.add_argument("--sweeps", default="30,35,40,45,50,60", metavar="DEG,DEG,...",
                       help="stance sweep angles, degrees, comma-separated (default 30,35,40,45,50,60)")
    sweep.add_argument("--duty", type=float, default=0.5,
                       help="duty factor of every walk (default 0.5: §1.4's stance as long as the recirculation)")
    sweep.add_argument("--offset", type=float, default=0.0, metavar="DEG",
                       help="mid-stance hip angle of every walk, degrees, + = toe behind the hip (default 0)")
    sweep.add_argument("--duration", type=float, default=6.0, metavar="S", help="simulated time per walk, s (default 6)")
    add_run_options(sweep, default_out="runs/walk-sweep")
    sweep.set_defaults(func=run_sweep)


def _gait_options(parser: argparse.ArgumentParser) -> None:
    g = RHEXLIB_GAIT
    parser.add_argument("--period", type=float, default=g.period, metavar="S",
                        help=f"clock period, s (default {g.period:g}, RHexLib's walk_cpg_period)")
    parser.add_argument("--duty", type=float, default=g.duty,
                        help=f"duty factor, fraction of the cycle in stance (default {g.duty:g}, RHexLib's walk_duty_factor)")
    parser.add_argument("--sweep", type=float, default=math.degrees(g.sweep), metavar="DEG",
                        help=f"stance sweep angle, degrees (default {math.degrees(g.sweep):.4g}, RHexLib's walk_sweep_angle)")
    parser.add_argument("--offset", type=float, default=math.degrees(g.offset), metavar="DEG",
                        help=f"mid-stance hip angle, degrees, + = toe behind the hip (default {math.degrees(g.offset):.4g}, "
                             "RHexLib's walk leg offset in this package's sign)")


def _settings(duration: float, start: float, stop: float | None, seed: int, longest_period: float) -> WalkSettings:
    """Check the timing: the run must reach at least one whole clock cycle after the settling time."""
    check_window(duration, start, stop, maximum=MAX_DURATION_S, needed=longest_period / 2 + SETTLE_S + longest_period,
                 why=f"half a cycle to lift a tripod, {SETTLE_S:g} s settling and one whole cycle to measure")
    return WalkSettings(duration=duration, start=start, stop=stop, settle=SETTLE_S, seed=seed)


def run_walk(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    gait = TripodGait(period=args.period, duty=args.duty, sweep=math.radians(args.sweep), offset=math.radians(args.offset))
    gait.check(params.motor.max_hip_speed, label="--")
    settings = _settings(args.duration, args.start, args.stop, args.seed, gait.period)
    out = check_out_dir(args.out)
    out.start()
    record = {"controller": "tripod", "gait": gait_record(gait), "start_s": settings.start, "stop_s": settings.stop}
    with progress_bar(args.duration, "walk", "s") as bar:
        summary, log = keep_interrupted(lambda: walk(params, gait, settings, progress=lambda t: bar.update(t - bar.n)),
                                        lambda partial: write_run(args.out, partial, params, seed=args.seed,
                                                                  summary=None, **record), args.out)
    write_run(args.out, log, params, seed=args.seed, summary=summary, **record)
    figures.leg_angles(log, args.out / "leg_angles.png")
    figures.leg_trajectory(log, args.out / "leg1_trajectory.png", leg=1, state_names=STATES)
    figures.body_motion(log, args.out / "body_motion.png")
    figures.horizontal_motion(log, args.out / "horizontal_motion.png")
    figures.electrical(log, args.out / "electrical.png")
    if args.json:
        print(dumps_json(summary))
    else:
        print(format_table(_walk_rows(summary), ["quantity", "value", "unit"],
                           title=f"rhex walk: 3d model, {summary.get('window_s', 0.0):.2f} s "
                                 f"({summary.get('cycles', 0)} cycles) after {SETTLE_S:g} s of walking"))
        print(f"wrote {args.out}/timeseries.csv, run.json and 5 figures")
    return exit_status(log, args.out)


def _walk_rows(s: dict) -> list[dict]:
    rows = [{"quantity": "mean speed", "value": s.get("speed_mps"), "unit": "m/s"},
            {"quantity": "rigid-leg rolling speed", "value": s["kinematic_speed_mps"], "unit": "m/s"},
            {"quantity": "mean electrical power", "value": s.get("power_w"), "unit": "W"},
            {"quantity": "specific resistance", "value": s.get("specific_resistance"), "unit": "1"}]
    if "roll_deg" in s:
        duty = s["duty_factor"]
        rows += [{"quantity": "roll min / max", "value": f"{s['roll_deg']['min']:.1f} / {s['roll_deg']['max']:.1f}", "unit": "deg"},
                 {"quantity": "pitch min / max", "value": f"{s['pitch_deg']['min']:.1f} / {s['pitch_deg']['max']:.1f}", "unit": "deg"},
                 {"quantity": "duty factor commanded", "value": duty["commanded"], "unit": ""},
                 {"quantity": "duty factor legs 1-6", "value": " ".join(f"{d:.3f}" for d in duty["measured"]), "unit": ""},
                 {"quantity": "legs down together", "value": ", ".join(
                     f"{'-'.join(map(str, g['legs'])) or 'none'} {100 * g['fraction']:.0f}%" for g in s["stance_groups"][:4]),
                  "unit": "% of time"},
                 {"quantity": "statically stable", "value": s["statically_stable"], "unit": ""},
                 {"quantity": "min support margin", "value": s["min_support_margin_m"] * 100, "unit": "cm"}]
    rows.append({"quantity": "failure", "value": s["failure"] or "none", "unit": ""})
    return rows


def _floats(text: str, option: str, unit: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError(f"{option} {text!r}: expected comma-separated numbers ({unit})") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} {text!r}: expected comma-separated finite numbers ({unit})")
    return values


def run_sweep(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    periods = _floats(args.periods, "--periods", "s")
    sweeps = _floats(args.sweeps, "--sweeps", "deg")
    if any(p <= 0 for p in periods):
        raise InputError(f"--periods {args.periods!r}: every period must be > 0 s")
    if any(not 0 < s < 360 for s in sweeps):
        raise InputError(f"--sweeps {args.sweeps!r}: every sweep must be above 0 and below 360 deg")
    if len(periods) * len(sweeps) > MAX_GRID:
        raise InputError(f"--periods x --sweeps has {len(periods) * len(sweeps)} walks; allowed: at most {MAX_GRID}")
    if not (math.isfinite(args.duty) and 0 < args.duty < 1):
        raise InputError(f"--duty = {args.duty} is out of range; allowed: 0 < duty < 1")
    if not (math.isfinite(args.offset) and abs(args.offset) < 90):
        raise InputError(f"--offset = {args.offset} deg is out of range; allowed: -90 to 90 deg")
    settings = _settings(args.duration, WalkSettings.start, None, args.seed, max(periods))
    gaits = [TripodGait(period=p, duty=args.duty, sweep=math.radians(s), offset=math.radians(args.offset))
             for p in periods for s in sweeps]
    reasons = []
    for gait in gaits:
        try:
            gait.check(params.motor.max_hip_speed)
        except InputError as exc:
            reasons.append(str(exc))
    if len(reasons) == len(gaits):
        raise InputError(f"no (period, sweep) pair of the grid is feasible, e.g. {reasons[0]}")
    check_out_dir(args.out).start()
    with progress_bar(len(gaits), "walk sweep", "walk") as bar:
        result = walk_sweep(params, periods, [math.radians(s) for s in sweeps], duty=args.duty,
                            offset=math.radians(args.offset), settings=settings, progress=lambda i: bar.update(1))
    write_csv(args.out / "walk_sweep.csv", result["rows"], SWEEP_COLUMNS)
    write_text(args.out / "walk_sweep.json", dumps_json(result) + "\n")
    speed_map(result, args.out / "walk_sweep_speed.png")
    if args.json:
        print(dumps_json(result))
        return 0
    print(format_table(result["rows"], SWEEP_COLUMNS,
                       title=f"Tripod walks, duty {args.duty:g}, offset {args.offset:g} deg, {args.duration:g} s each"))
    best, thesis = result["fastest_statically_stable"], result["thesis"]
    if best is None:
        print("no walk of the grid was statically stable")
    else:
        print(f"fastest statically stable walk: {best['speed_mps']:.3f} m/s at period {best['period_s']:g} s, sweep "
              f"{best['sweep_deg']:g} deg, duty {args.duty:g} ({best['power_w']:.0f} W, specific resistance "
              f"{best['specific_resistance']:.2f}); §1.4 predicts ~{thesis['speed_mps']:g} m/s")
    print(f"criterion: {result['criterion']}")
    print(f"wrote {args.out}/walk_sweep.csv, walk_sweep.json and walk_sweep_speed.png")
    return 0
