"""``rhex gyro``: calibrate a simulated gyro on the rotary stage (§3.6), integrate a gyro log (§3.4), list the Table 4 presets.

Degrees appear only here, in option values, tables, JSON printed and CSV written, and each says so.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation
from numpy.typing import NDArray

from rhex.cli.output import check_output_file, dumps_json, format_table, output_path, write_csv
from rhex.errors import InputError
from rhex.estimation.calibration import calibrate_on_rotary_stage
from rhex.estimation.calibration_figure import plot_calibration_residuals
from rhex.estimation.calibration_file import AXIS_NAMES, GyroCalibration, load_calibration, save_calibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.estimation.gyro_log import load_gyro_log
from rhex.estimation.integrators import integrate_direction_cosine, integrate_quaternion
from rhex.estimation.quaternions import (
    dcm_from_quaternion,
    euler_rpy_from_dcm,
    euler_rpy_from_quaternion,
    quaternion_from_euler_rpy,
)
from rhex.sensing.gyro import DEG, DEG_PER_HOUR, PRESETS, GyroUnit, gyro_preset

CALIBRATION_COLUMNS = [
    "axis", "time shift (ms)", "samples fitted", "before rms (°/s)", "before max (°/s)", "after rms (°/s)", "after max (°/s)",
]
ATTITUDE_COLUMNS = ["time_s", "roll_deg", "pitch_deg", "yaw_deg", "q_x", "q_y", "q_z", "q_w"]
PRESET_COLUMNS = [
    "gyro", "name", "range (°/s)", "ARW ((°/h)/√Hz)", "bias turn-on (°/s)", "bias wander (°/s)", "wander tau (s)",
    "scale err (%)", "nonlin (% FS)", "misalign (°)", "bandwidth (Hz)", "update (Hz)", "latency (ms)", "step (°/s)",
]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "gyro", help="gyro models, rotary-stage calibration and attitude integration (ch. 3)",
        description="Rate gyros of Table 4: calibrate a simulated unit on the rotary stage (§3.6), "
                    "integrate a gyro log to attitude (§3.4), or list the presets.")
    sub = parser.add_subparsers(dest="gyro_command", metavar="SUBCOMMAND", required=True)
    names = ", ".join(PRESETS)

    calibrate = sub.add_parser(
        "calibrate", help="sweep a simulated gyro on the rotary stage and fit its error polynomials (§3.6)",
        description="Sweep a simulated unit about each axis on the rotary stage from about -FS to +FS, then run "
                    "§3.6's pipeline (time shift, rapid changes removed, 50 Hz Butterworth, degree-5 fit). Writes "
                    "the calibration JSON (rad/s) and prints the rate error before and after (°/s), as Fig. 34.")
    calibrate.add_argument("--gyro", required=True, metavar="NAME", help=f"preset: {names}")
    calibrate.add_argument("--out", required=True, type=output_path, metavar="FILE", help="calibration file to write (JSON)")
    calibrate.add_argument("--figure", type=output_path, metavar="FILE.png", help="also draw error against rate, before and after (PNG)")
    calibrate.add_argument("--unit-seed", type=int, default=0, help="which manufactured unit (misalignment, scale factors; default 0)")
    calibrate.add_argument("--seed", type=int, default=0, help="seed of the sweeps and the gyro noise (default 0)")
    calibrate.add_argument("--json", action="store_true", help="print the result as JSON (°/s, ms) instead of a table")
    calibrate.set_defaults(func=run_calibrate)

    integrate = sub.add_parser(
        "integrate", help="integrate a gyro log (CSV) to roll, pitch and yaw (§3.4)",
        description="Integrate a gyro log by quaternions (Eq. 17-19) or direction cosines (Eq. 14-16), after the "
                    "gyro interface (§3.5) if a calibration file is given. The log needs time_s and rate_x/y/z columns with a unit suffix, "
                    "_dps (°/s) or _radps (rad/s). Writes time_s, roll/pitch/yaw in degrees (z-y'-x'' Euler angles) "
                    "and the quaternion [x, y, z, w] (scalar last) at each log time.")
    integrate.add_argument("--log", required=True, type=Path, metavar="FILE.csv", help="gyro log to integrate")
    integrate.add_argument("--out", required=True, type=output_path, metavar="FILE.csv", help="attitude CSV to write")
    integrate.add_argument("--calibration", type=Path, metavar="FILE", help="calibration file from 'rhex gyro calibrate' (optional)")
    integrate.add_argument("--initial-rpy-deg", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("ROLL", "PITCH", "YAW"),
                           help="attitude at the first sample, degrees (default 0 0 0)")
    integrate.add_argument("--method", choices=("quaternion", "dcm"), default="quaternion",
                           help="quaternion (Eq. 17-19, the thesis's choice) or direction cosines (Eq. 14-16)")
    integrate.add_argument("--json", action="store_true", help="print the summary as JSON instead of a table")
    integrate.set_defaults(func=run_integrate)

    presets = sub.add_parser("presets", help="list the Table 4 gyro presets",
                             description="The gyro presets and their error-model parameters (table in degrees; JSON in SI units).")
    presets.add_argument("--json", action="store_true", help="print the presets as JSON, SI units")
    presets.set_defaults(func=run_presets)


def run_calibrate(args: argparse.Namespace) -> int:
    spec = gyro_preset(args.gyro)
    for option, value in (("--unit-seed", args.unit_seed), ("--seed", args.seed)):
        if value < 0:
            raise InputError(f"{option} = {value} is out of range; allowed: 0 or more")
    check_output_file("--out", args.out)
    if args.figure is not None:
        check_output_file("--figure", args.figure)
        if args.figure.suffix.lower() != ".png":
            raise InputError(f"--figure {args.figure}: give a file name ending in .png")
    unit = GyroUnit.draw(spec, unit_seed=args.unit_seed)
    calibration, residuals = calibrate_on_rotary_stage(unit, rng=np.random.default_rng(args.seed))
    save_calibration(calibration, args.out)
    if args.figure is not None:
        title = f"{spec.name} (unit {args.unit_seed}): rate error vs rate, §3.6 / Fig. 34"
        plot_calibration_residuals(residuals, args.figure, title=title)
    rows = _calibration_rows(calibration)
    if args.json:
        mean, low, high = calibration.temperature_c
        print(dumps_json({
            "gyro": spec.slug, "unit_seed": args.unit_seed, "seed": args.seed,
            "calibration_file": str(args.out), "figure": None if args.figure is None else str(args.figure),
            "temperature_c": {"mean": mean, "min": low, "max": high}, "axes": rows,
        }))
        return 0
    table_rows = [dict(zip(CALIBRATION_COLUMNS, row.values())) for row in rows]
    title = f"{spec.name}, unit {args.unit_seed}: rate error before and after compensation (§3.6)"
    print(format_table(table_rows, CALIBRATION_COLUMNS, title=title))
    print(f"wrote {args.out}" + ("" if args.figure is None else f" and {args.figure}"))
    return 0


def run_integrate(args: argparse.Namespace) -> int:
    log = load_gyro_log(args.log)
    interface = GyroInterface() if args.calibration is None else GyroInterface.from_calibration(load_calibration(args.calibration))
    initial_rpy = np.array(args.initial_rpy_deg, dtype=float)
    if not (np.all(np.isfinite(initial_rpy)) and abs(initial_rpy[1]) <= 90.0):
        given = " ".join(map(str, args.initial_rpy_deg))
        raise InputError(f"--initial-rpy-deg {given}: angles must be finite and pitch within ±90 degrees")
    check_output_file("--out", args.out)
    if args.out.resolve() == args.log.resolve():
        raise InputError(f"--out {args.out} is the log itself; give another file")
    rates = interface.correct(log.body_rate_rad_s)
    start = quaternion_from_euler_rpy(initial_rpy * DEG)
    if args.method == "quaternion":
        attitude = integrate_quaternion(rates[:-1], sample_period_s=np.diff(log.time_s), initial_quaternion_xyzw=start)
        rpy_deg = euler_rpy_from_quaternion(attitude) / DEG
    else:
        dcm = integrate_direction_cosine(rates[:-1], sample_period_s=np.diff(log.time_s), initial_dcm=dcm_from_quaternion(start))
        rpy_deg = euler_rpy_from_dcm(dcm) / DEG
        attitude = Rotation.from_matrix(dcm).as_quat()            # SciPy's order is scalar last, as Eq. 17
    write_csv(args.out, _attitude_rows(log.time_s, rpy_deg, attitude), ATTITUDE_COLUMNS)
    summary = {
        "log": str(args.log), "out": str(args.out),
        "calibration": None if args.calibration is None else str(args.calibration), "method": args.method,
        "samples": int(log.time_s.size), "duration_s": float(log.time_s[-1] - log.time_s[0]),
        "final_roll_deg": float(rpy_deg[-1, 0]), "final_pitch_deg": float(rpy_deg[-1, 1]), "final_yaw_deg": float(rpy_deg[-1, 2]),
    }
    if args.json:
        print(dumps_json(summary))
        return 0
    how = "quaternions (Eq. 17-19)" if args.method == "quaternion" else "direction cosines (Eq. 14-16)"
    print(format_table([summary], list(summary), title=f"Gyro log integrated by {how}; angles in degrees"))
    return 0


def run_presets(args: argparse.Namespace) -> int:
    if args.json:
        print(dumps_json([dataclasses.asdict(spec) for spec in PRESETS.values()]))
        return 0
    rows = [
        dict(zip(PRESET_COLUMNS, (
            spec.slug, spec.name, spec.input_range_rad_s / DEG, spec.angle_random_walk_rad_s_per_sqrt_hz / DEG_PER_HOUR,
            spec.bias_turn_on_rad_s / DEG, spec.bias_instability_rad_s / DEG, spec.bias_correlation_time_s,
            100.0 * spec.scale_factor_error_std, 100.0 * spec.nonlinearity_of_full_scale, spec.misalignment_std_rad / DEG,
            spec.bandwidth_hz, spec.update_rate_hz, 1e3 * spec.latency_s, spec.quantisation_step_rad_s / DEG,
        )))
        for spec in PRESETS.values()
    ]
    print(format_table(rows, PRESET_COLUMNS, title="Gyro presets (Table 4; update '-' = analog, sampled by the host ADC)"))
    return 0


def _calibration_rows(calibration: GyroCalibration) -> list[dict[str, Any]]:
    return [
        {
            "axis": AXIS_NAMES[fit.axis],
            "time_shift_ms": 1e3 * fit.time_shift_s,
            "samples_fitted": fit.samples_fitted,
            "residual_before_rms_dps": fit.residual_before_rms_rad_s / DEG,
            "residual_before_max_dps": fit.residual_before_max_rad_s / DEG,
            "residual_after_rms_dps": fit.residual_after_rms_rad_s / DEG,
            "residual_after_max_dps": fit.residual_after_max_rad_s / DEG,
        }
        for fit in calibration.axes
    ]


def _attitude_rows(
    time_s: NDArray[np.float64], rpy_deg: NDArray[np.float64], quaternion_xyzw: NDArray[np.float64]
) -> Iterator[dict[str, float]]:
    """The attitude CSV's rows, made one at a time as the writer asks for them."""
    for row in np.column_stack([time_s, rpy_deg, quaternion_xyzw]):
        yield dict(zip(ATTITUDE_COLUMNS, row.tolist()))
