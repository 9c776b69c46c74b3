"""``rhex pitch-drop``: the pitch-control drop tests of §5.4 (Fig. 52-58), kinematic or touchdown-plane."""

from __future__ import annotations

import argparse
import math
import sys

from rhex.cli.common import add_run_options, check_out_dir, params_from_args, progress_bar
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.control.pitch_control import check_moment, touchdown_plane_angles
from rhex.errors import InputError, SimulationDiverged
from rhex.experiments.pitch_drop import (METHODS, REACHABLE_PLANES, THESIS_MIDDLE_ANGLE, THESIS_MOMENTS,
                                         THESIS_TOUCHDOWN_ANGLE, RigSettings, label, pitch_drop, plot_overlay,
                                         plot_trial)
from rhex.files import write_text
from rhex.simulation.provenance import run_record

MAX_COMMANDS = 20
COLUMNS = {
    "kinematic": ["moment_nm", "moment_thesis_sign_nm", "touchdown_ms", "window_start_ms", "liftoff_ms", "stance_ms",
                  "pitch_liftoff_deg", "pitch_rate_liftoff_dps", "peak_pitch_rate_dps", "pitch_caught_deg",
                  "saturated_front", "saturated_rear", "front_left_model", "rear_left_model"],
    "plane": ["plane_deg", "hip_front_deg", "hip_middle_deg", "hip_rear_deg", "touchdown_front_ms",
              "touchdown_middle_ms", "touchdown_rear_ms", "detected_front_ms", "detected_middle_ms",
              "detected_rear_ms", "liftoff_ms", "stance_ms", "pitch_liftoff_deg", "pitch_rate_liftoff_dps",
              "peak_pitch_rate_dps", "pitch_caught_deg"],
}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "pitch-drop", help="drop the robot level and control its pitch in stance (§5.4, Fig. 52-58)",
        description="The pitch-control drop tests of §5.4: release the sagittal robot level from --height, "
                    "control its pitch in stance (kinematic: a commanded pitch moment through Eq. 32; plane: the "
                    "toes on a touchdown plane, Eq. 34) and catch it at the apex of its first bounce. Per command: "
                    "pitch and pitch rate at liftoff, the peak pitch rate after impact, figures like Fig. 53-58. "
                    "Signs: pitch and moments about +y, positive nose down (the thesis's are nose up, so its "
                    "+100 N*m is -100 here); planes positive = front toes lower; angles in degrees, toes ahead "
                    "of the hips positive.")
    parser.add_argument("--method", choices=METHODS, default="kinematic",
                        help="kinematic pitch control (Eq. 24-33) or touchdown plane control (Eq. 34)")
    parser.add_argument("--moments", metavar="N,N,...",
                        help="kinematic: pitch moments to command, N*m, positive nose down, comma-separated "
                             "(default -100,0,100, §5.4); write --moments=-100,0,100")
    parser.add_argument("--touchdown-angle", type=float, metavar="DEG",
                        help="kinematic: every leg's angle at touchdown, degrees, toes ahead (default 10, §5.4)")
    parser.add_argument("--planes", metavar="DEG,DEG,...",
                        help="plane: touchdown plane angles, degrees, positive = front toes lower (default -1,0,1: "
                             "§5.4's -2,0,2 are beyond the legs' reach at 15 deg)")
    parser.add_argument("--middle-angle", type=float, metavar="DEG",
                        help="plane: the middle legs' angle at touchdown, degrees, toes ahead (default 15, §5.4)")
    parser.add_argument("--height", type=float, default=25.0, metavar="CM",
                        help="release height of the lowest toe above the floor, cm (default 25)")
    add_run_options(parser, default_out="runs/pitch-drop")
    parser.set_defaults(func=run)


def _numbers(option: str, text: str, unit: str) -> list[float]:
    try:
        values = [float(item) + 0.0 for item in text.split(",")]     # + 0.0: -0 is 0
    except ValueError:
        raise InputError(f"{option} expects numbers separated by commas ({unit}), e.g. {option}=-1,0,1; "
                         f"got {text!r}") from None
    if not 1 <= len(values) <= MAX_COMMANDS:
        raise InputError(f"{option} has {len(values)} values; allowed: 1 to {MAX_COMMANDS}")
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{option} values must be finite numbers ({unit}), got {text!r}")
    if len(set(values)) != len(values):
        raise InputError(f"{option} repeats a value: {text!r}")
    return values


OPTIONS = {"kinematic": ("moments", "touchdown_angle"), "plane": ("planes", "middle_angle")}


def _commands(args: argparse.Namespace) -> tuple[list[float], float]:
    """The commands (N*m or rad) and the posture angle (rad), from the options that go with --method."""
    for method, names in OPTIONS.items():
        for name in names:
            if method != args.method and getattr(args, name) is not None:
                raise InputError(f"--{name.replace('_', '-')} applies to --method {method}, not to --method "
                                 f"{args.method}")
    if args.method == "kinematic":
        moments = list(THESIS_MOMENTS) if args.moments is None else _numbers("--moments", args.moments, "N*m")
        angle = THESIS_TOUCHDOWN_ANGLE if args.touchdown_angle is None else math.radians(args.touchdown_angle)
        return moments, angle
    planes = (list(REACHABLE_PLANES) if args.planes is None
              else [math.radians(v) for v in _numbers("--planes", args.planes, "deg")])
    return planes, THESIS_MIDDLE_ANGLE if args.middle_angle is None else math.radians(args.middle_angle)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    commands, angle = _commands(args)
    if not (math.isfinite(args.height) and 1.0 <= args.height <= 100.0):
        raise InputError(f"--height = {args.height} cm is out of range; allowed: 1 to 100 cm")
    out = check_out_dir(args.out)
    options = "--moments, --touchdown-angle" if args.method == "kinematic" else "--planes, --middle-angle"
    for command in commands:    # every command is checked before anything runs or is written
        try:
            if args.method == "kinematic":
                check_moment(command, angle, params)
            else:
                touchdown_plane_angles(angle, command, params)
        except InputError as exc:
            raise InputError(f"{options}: {exc}") from None
    settings = RigSettings(height=args.height / 100, seed=args.seed)
    out.start()
    try:
        with progress_bar(len(commands), "pitch drops", "drop") as bar:
            result, trials = pitch_drop(params, args.method, commands, angle, settings, progress=lambda i: bar.update(1))
    except SimulationDiverged as exc:
        print(f"rhex: {exc}; nothing was written", file=sys.stderr)
        return 1
    columns = COLUMNS[args.method]
    write_csv(args.out / "pitch_drop.csv", result["trials"], columns)
    record = run_record(params, seed=args.seed, model="sagittal")
    write_text(args.out / "pitch_drop.json", dumps_json({"provenance": record, **result}) + "\n")
    for trial in trials:
        trial.log.write_csv(args.out / f"timeseries_{label(trial)}.csv")
        plot_trial(trial, args.out / f"{label(trial)}.png")
    plot_overlay(trials, args.out / "pitch_drop_all.png")
    if args.json:
        print(dumps_json(result))
        return 0
    title = (f"Kinematic pitch control drop test (§5.4), touchdown angle {math.degrees(angle):g} deg; N about +y, "
             "+ nose down (thesis sign = -N)" if args.method == "kinematic" else
             f"Touchdown plane drop test (§5.4), middle legs at {math.degrees(angle):g} deg; plane + = front toes lower")
    print(format_table(result["trials"], columns, title=title))
    if args.method == "kinematic":
        c = result["reaction_factor"]
        print(f"Eq. 32 reaction factor {c['used']:.3f} from Table 9 (thesis: {c['thesis']}, = 0.1/(0.1 + 7.6*0.2^2) "
              f"= {c['thesis_from']:.4f}, its I0 = 0.1 kg*m^2)")
    print("§5.5 reports substantial control over pitch for both methods and, for the kinematic method, a stronger "
          "response to negative commands (thesis sign).")
    print(f"Here ({result['findings']['measure']}): {result['findings']['verdict']}")
    print(f"wrote {args.out}/pitch_drop.csv, pitch_drop.json, {len(trials)} time series and {len(trials) + 1} figures")
    return 0
