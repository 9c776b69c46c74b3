"""``rhex pitch-pronk``: speed trials with pitch feedback on the gyro's estimate in the pronk (§5.5)."""

from __future__ import annotations

import argparse

from rhex.cli.common import (add_legs_option, add_model_option, add_run_options, add_trial_options, check_out_dir,
                             check_positive, check_trials, params_from_args, progress_bar)
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.control.pitch_pronk import METHODS
from rhex.errors import InputError
from rhex.experiments.pitch_pronking import pitch_pronking, plot_pitch, trial_settings
from rhex.files import write_text
from rhex.simulation.provenance import run_record

SUMMARY_COLUMNS = ["method", "runs", "successes", "speed_mps", "power_w", "specific_resistance", "timed_runs",
                   "timed_speed_mps", "timed_power_w", "timed_specific_resistance", "pitch_range_deg",
                   "estimate_error_max_deg", "slip_mm", "skid_share", "reversal_share", "command_mean_abs",
                   "command_limited_share", "startup_stubs"]
TRIAL_COLUMNS = ["method", "run", "success", "elapsed_s", "speed_mps", "power_w", "specific_resistance",
                 "stance_time_ms", "pitch_range_deg", "max_abs_pitch_deg", "estimate_error_max_deg", "slip_mm", "slip_front_mm",
                 "slip_middle_mm", "slip_rear_mm", "skid_share", "reversal_share", "command_mean_abs",
                 "command_limited_share", "failure", "startup_failure"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "pitch-pronk", help="speed trials with pitch feedback in the pronk: none, kinematic, plane (§5.5)",
        description="The Table 6 speed trials with the VG941-3D gyro fitted and pitch feedback on its estimate "
                    "(bias averaged over a still second before the start, §3.3): none, kinematic pitch control "
                    "in stance (Eq. 32, N = -(kp pitch + kd rate)) or touchdown-plane control in flight (Eq. 34, "
                    "plane = k pitch). Per method: successes, speed, power, specific resistance, pitch range, "
                    "toe slip (skidding) and hip reversals in stance, against §5.5. Signs: pitch and N positive "
                    "nose down (the thesis's are nose up); plane positive = front toes lower.")
    add_trial_options(parser, runs=10, runs_help="runs per method (default 10)")
    parser.add_argument("--methods", default=",".join(METHODS), metavar="M,M,...",
                        help=f"comma-separated, from {', '.join(METHODS)} (default all)")
    add_model_option(parser)
    parser.add_argument("--gain-scale", type=float, default=1.0, metavar="X",
                        help="multiply every feedback gain by X (default 1: the physically chosen gains)")
    add_legs_option(parser)
    add_run_options(parser, default_out="runs/pitch-pronk")
    parser.set_defaults(func=run)


def _methods(text: str) -> list[str]:
    methods = [m.strip() for m in text.split(",")]
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise InputError(f"--methods {text!r}: unknown {', '.join(map(repr, unknown))}; allowed: {', '.join(METHODS)}")
    if len(set(methods)) != len(methods):
        raise InputError(f"--methods {text!r} repeats a method")
    return methods


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    methods = _methods(args.methods)
    check_trials(args)
    check_positive("--gain-scale", args.gain_scale, maximum=1000.0)
    out = check_out_dir(args.out)
    settings = trial_settings(args.runs, timeout=args.timeout, seed=args.seed)
    out.start()
    with progress_bar(args.runs * len(methods), "pitch-pronk trials", "run") as bar:
        result, examples = pitch_pronking(params, methods, settings, kind=args.model, gain_scale=args.gain_scale,
                                          progress=lambda i: bar.update(1))
    write_csv(args.out / "pitch_pronk.csv", result["trials"], TRIAL_COLUMNS)
    write_csv(args.out / "pitch_pronk_summary.csv", result["summary"], SUMMARY_COLUMNS)
    record = run_record(params, seed=args.seed, model=args.model)
    write_text(args.out / "pitch_pronk.json", dumps_json({"provenance": record, **result}) + "\n")
    plot_pitch(examples, args.out / "pitch_pronk.png", f"Run 1 per method ({args.model}; gyro {result['gyro']})")
    if args.json:
        print(dumps_json(result))
        return 0
    g = result["gains"]
    print(format_table(result["summary"], SUMMARY_COLUMNS,
                       title=f"Pitch feedback in the pronk, {args.runs} runs per method (speed, power, ε over "
                             "successful runs; timed_*: every run that crossed both lines)"))
    print(f"gains: kp {g['kp_nm_per_rad']:.3g} N*m/rad, kd {g['kd_nms_per_rad']:.3g} N*m*s/rad, plane "
          f"{g['plane_rad_per_rad']:.3g} rad/rad (scale {g['scale']:g}); command_mean_abs: |N| in N*m (kinematic) "
          "or |plane| in rad; skid: a contact slipping over 5 mm; reversal: a front/rear stance with the hip "
          "turning forwards faster than 1 rad/s")
    for s in result["summary"]:
        if s["failures"]:
            print(f"{s['method']} failures: " + "; ".join(f"{n} x {why}" for why, n in s["failures"].items()))
    print("§5.5: plane control 'appeared to disturb the robot's touchdown angles enough to cause skidding'; "
          "kinematic control 'disrupted the backward motion of the legs during stance with forward torques'.")
    print(f"wrote {args.out}/pitch_pronk.csv, pitch_pronk_summary.csv, pitch_pronk.json, pitch_pronk.png")
    return 0
