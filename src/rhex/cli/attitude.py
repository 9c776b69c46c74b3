"""``rhex attitude-trials``: §3.7's attitude-estimator trials (Table 5) for the Table 4 gyros, calibrated or not, and fused.

Degrees appear only here, in the table, the CSV, the JSON and the figure, each named so.
"""

from __future__ import annotations

import argparse

from rhex.cli.common import add_legs_option, add_run_options, check_out_dir, check_positive, params_from_args, progress_bar
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.errors import InputError
from rhex.experiments.attitude_trials import (
    LENGTHS,
    MEASURES,
    MOTIONS,
    TABLE5,
    VARIANTS,
    AttitudeTrialSettings,
    attitude_trials,
    plot_error_growth,
)
from rhex.files import write_text
from rhex.sensing.accelerometer import ACCELEROMETER_PRESETS, accelerometer_preset
from rhex.sensing.gyro import PRESETS, gyro_preset

MAX_TRIALS = 100
MAX_DURATION_S = 3600.0
COLUMNS = ["gyro", "variant"] + [f"{axis}_{length}_rms_deg" for length in LENGTHS for axis in ("pitch", "yaw", "roll", "tilt")] + [
    "pitch_long_max_deg", "meets_spec", "failure_reasons"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "attitude-trials", help="§3.7's attitude trials (Table 5) for each gyro: uncalibrated, calibrated, fused",
        description="Simulate the §3.7 trials on the 3D model (a rest, then the chosen motion; ten one-minute trials "
                    "and one ten-minute trial by default) and estimate the attitude with each Table 4 gyro: raw rates, "
                    "rates through the rotary-stage calibration (§3.5-3.6), and the calibrated gyro fused with an "
                    "accelerometer (Kalman filter, §3.8). Prints the RMS over trials of the final pitch, yaw and roll "
                    "errors against the simulation's true attitude (degrees, as Table 5) and why a variant misses §3.7's "
                    "3 degrees per minute; writes attitude_trials.json, attitude_trials.csv and error_growth.png to --out.")
    parser.add_argument("--gyro", default="all", metavar="NAME|all", help=f"gyro preset ({', '.join(PRESETS)}) or all (default)")
    protocol = AttitudeTrialSettings()        # §3.7
    parser.add_argument("--trials", type=int, default=protocol.trials, metavar="N",
                        help=f"number of short trials (default {protocol.trials}, §3.7)")
    parser.add_argument("--duration-short", type=float, default=protocol.short_s, metavar="S",
                        help=f"motion time of a short trial, s (default {protocol.short_s:g}, §3.7)")
    parser.add_argument("--duration-long", type=float, default=protocol.long_s, metavar="S",
                        help=f"motion time of the one long trial, s (default {protocol.long_s:g}, §3.7)")
    parser.add_argument("--controller", choices=sorted(MOTIONS), default="pronk-room",
                        help="the motion after the rest; " + "; ".join(f"{k}: {v[1]}" for k, v in MOTIONS.items()))
    parser.add_argument("--accelerometer", default=protocol.accelerometer, metavar="NAME",
                        help=f"accelerometer preset for the fusion ({', '.join(ACCELEROMETER_PRESETS)}; "
                             f"default {protocol.accelerometer})")
    parser.add_argument("--unit-seed", type=int, default=protocol.unit_seed,
                        help=f"which manufactured gyro and accelerometer units (default {protocol.unit_seed})")
    add_legs_option(parser, None, help="leg set (default: four-bar, RHex's pronking legs, for the pronking motions; "
                                       "radial for stand and tripod)")
    add_run_options(parser, default_out="runs/attitude-trials")
    parser.set_defaults(func=run)


def _gyros(name: str) -> list[str]:
    if name.strip().lower() == "all":
        return list(PRESETS)
    return [gyro_preset(name).slug]


def run(args: argparse.Namespace) -> int:
    if args.legs is None:
        args.legs = "four-bar" if args.controller.startswith("pronk") else "radial"
    params = params_from_args(args)
    gyros = _gyros(args.gyro)
    accelerometer_preset(args.accelerometer)
    if not 1 <= args.trials <= MAX_TRIALS:
        raise InputError(f"--trials = {args.trials} is out of range; allowed: 1 to {MAX_TRIALS}")
    check_positive("--duration-short", args.duration_short, maximum=MAX_DURATION_S, unit="s")
    check_positive("--duration-long", args.duration_long, maximum=MAX_DURATION_S, unit="s")
    if args.unit_seed < 0:                      # --seed is checked with the parameters
        raise InputError(f"--unit-seed = {args.unit_seed} is out of range; allowed: 0 or more")
    out = check_out_dir(args.out)
    settings = AttitudeTrialSettings(trials=args.trials, short_s=args.duration_short, long_s=args.duration_long,
                                     unit_seed=args.unit_seed, seed=args.seed, accelerometer=args.accelerometer.strip().lower())

    out.start()
    with progress_bar(args.trials + 1 + len(gyros), "attitude trials", "step") as bar:
        result, curves = attitude_trials(params, motion=MOTIONS[args.controller][0], gyros=gyros, settings=settings,
                                         motion_name=args.controller, progress=lambda label: bar.update(1))
    rows = _rows(result)
    write_text(args.out / "attitude_trials.json", dumps_json(result) + "\n")
    write_csv(args.out / "attitude_trials.csv", rows, COLUMNS)
    plot_error_growth(curves, args.out / "error_growth.png",
                      title=f"Attitude error growth, {args.controller}, {args.duration_long:g} s trial (dashed: §3.7's 3°)")
    if args.json:
        print(dumps_json(result))
        return 0
    short, long = f"{args.duration_short:g} s", f"{args.duration_long:g} s"
    title = (f"Attitude trials ({args.controller}; {args.trials} x {short} and 1 x {long}): RMS over trials of the final "
             f"error (deg); short/long = {short}/{long}")
    print(format_table([{k: v for k, v in row.items() if k != "failure_reasons"} for row in rows], COLUMNS[:-1], title=title))
    reference = result["reference"]
    print(f"Table 5 (VG941-3D, pronking): pitch {TABLE5['short']['pitch_rms_deg']} / yaw {TABLE5['short']['yaw_rms_deg']} deg over "
          f"1 min, {TABLE5['long']['pitch_rms_deg']} / {TABLE5['long']['yaw_rms_deg']} deg over 10 min. True rates integrated: "
          + ", ".join(f"{length} pitch {reference[length]['pitch_rms_deg']:.3f} deg" for length in LENGTHS))
    print(f"target: {result['spec_limit_deg']:.3g} deg over {short} (§3.7: 3 deg per minute). {result['yaw_note']}.")
    for row in rows:
        for reason in row["failure_reasons"].split(" | ") if row["failure_reasons"] else []:
            print(f"  {row['gyro']} {row['variant']}: {reason}")
    print(f"wrote {args.out}/attitude_trials.json, attitude_trials.csv and error_growth.png")
    return 0


def _rows(result: dict) -> list[dict]:
    rows = []
    for slug, gyro in result["gyros"].items():
        for variant in VARIANTS:
            entry = gyro[variant]
            row = {"gyro": slug, "variant": variant, "meets_spec": entry["meets_spec"],
                   "failure_reasons": " | ".join(entry["failure_reasons"])}
            for length in LENGTHS:
                for axis in MEASURES:
                    row[f"{axis}_{length}_rms_deg"] = entry[length][f"{axis}_rms_deg"]
            row["pitch_long_max_deg"] = entry["long"]["pitch_max_deg"]
            rows.append(row)
    return rows
