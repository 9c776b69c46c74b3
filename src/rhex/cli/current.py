"""``rhex current validate``: the §2.3 motor-model validation (Eq. 10 against a Hall sensor, Fig. 8-12)."""

from __future__ import annotations

import argparse
import math
import sys

from rhex.cli.common import add_legs_option, add_run_options, check_out_dir, progress_bar, walk_and_pronk_params
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.errors import InputError
from rhex.experiments.current_validation import ANALYSIS_START, current_validation, sensor_summary, write_figures
from rhex.files import write_text
from rhex.simulation.provenance import run_record

MAX_DURATION_S = 600.0
MIN_DURATION_S = ANALYSIS_START + 0.5    # at least half a second of gait to analyse

COLUMNS = [
    "run", "model", "RMS error (A)", "RMS error (% FS)", "thesis (% FS)", "coefficient a", "thesis a",
    "corrected (% FS)", "thesis corrected (% FS)", "corr(error, I)", "error/I slope", "RMS current (A)",
]
BUDGET_COLUMNS = [
    "run", "Eq. 10 on plant inputs (A)", "+ encoder speed (A)",
    "+ measured V_s (A)", "Hall sensor alone (A)", "total (A)",
]
BUDGET_KEYS = ["eq10_on_plant_inputs", "with_encoder_speed", "with_measured_bus_voltage",
               "hall_sensor_alone", "total"]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "current", help="motor-current model validation (§2.3)",
        description="The motor-current model of §2.2 (Eq. 10) against a simulated Hall sensor (§2.3).")
    sub = parser.add_subparsers(dest="current_command", metavar="SUBCOMMAND", required=True)
    validate = sub.add_parser(
        "validate", help="walk and pronk, compare Eq. 10 with a Hall sensor: RMS error, regression, Fig. 8-12",
        description="Record a tripod walk (3D model) and a pronk (sagittal model), measure every motor's current "
                    "with a simulated Honeywell CSLB1AD Hall sensor (0.32 A RMS at 5 A, Fig. 12) and compare it "
                    "with Eq. 10 computed from the logged duty, measured bus voltage and encoder speed. Prints, per "
                    "run, the RMS error (A, % of the 10 A full scale), the regression coefficient of measured on "
                    "estimate and the corrected error beside the thesis's, and an error budget; writes "
                    "current_validation.csv, current_validation.json and the figures (PNG) of Fig. 8-12.")
    validate.add_argument("--duration", type=float, default=5.0, metavar="S",
                          help=f"simulated time of each run, s (default 5; the first {ANALYSIS_START:g} s are start-up)")
    add_legs_option(validate, help="leg set of the pronking run (default four-bar, RHex's pronking legs, ch. 6); "
                                   "the walking run uses the radial legs")
    add_run_options(validate, default_out="runs/current")
    validate.set_defaults(func=run_validate)


def run_validate(args: argparse.Namespace) -> int:
    params, pronk_params = walk_and_pronk_params(args)
    if not (math.isfinite(args.duration) and MIN_DURATION_S <= args.duration <= MAX_DURATION_S):
        raise InputError(f"--duration = {args.duration} s is out of range; allowed: {MIN_DURATION_S:g} to "
                         f"{MAX_DURATION_S:g} s")
    out = check_out_dir(args.out)
    out.start()
    with progress_bar(2 * args.duration, "current validation", "s") as bar:
        analyses, logs = current_validation(params, args.duration, args.seed, progress=lambda t: bar.update(t - bar.n),
                                            pronk_params=pronk_params)
    result = {name: a.summary for name, a in analyses.items()}
    result["sensor"] = sensor_summary()
    result["settings"] = {"duration_s": args.duration, "seed": args.seed, "analysis_start_s": ANALYSIS_START,
                          "full_scale_a": params.drive.continuous_current}
    rows = [_row(a.summary) for a in analyses.values()]
    budget_rows = [{"run": a.name, **dict(zip(BUDGET_COLUMNS[1:], (a.summary["error_budget_a"][k] for k in BUDGET_KEYS)))}
                   for a in analyses.values()]
    write_csv(args.out / "current_validation.csv", [{**r, **b} for r, b in zip(rows, budget_rows)],
              COLUMNS + BUDGET_COLUMNS[1:])
    record = {**result, "record": run_record(params, seed=args.seed, pronking_params=pronk_params.to_dict(),
                                             pronking_legs=args.legs)}
    write_text(args.out / "current_validation.json", dumps_json(record) + "\n")
    figures = write_figures(analyses, args.out, args.seed)
    if args.json:
        print(dumps_json(result))
    else:
        print(format_table(rows, COLUMNS, title="Eq. 10 against the Hall sensor (§2.3); error = estimate - measured, "
                                                 f"FS = {params.drive.continuous_current:g} A"))
        print()
        print(format_table(budget_rows, BUDGET_COLUMNS,
                           title="Error budget: RMS error (A) as Eq. 10's inputs move from the plant's to the robot's"))
        print(f"wrote {args.out}/current_validation.csv, current_validation.json and {len(figures)} figures")
    failed = [f"{name}: {log.failure}" for name, log in logs.items() if not log.complete]
    if failed:
        print(f"rhex: {'; '.join(failed)}; the figures in {args.out} cover the partial runs", file=sys.stderr)
        return 1
    return 0


def _row(s: dict) -> dict:
    t = s["thesis"]
    low, high = t["regression_coefficient"]
    return {
        "run": s["run"], "model": s["model"], "RMS error (A)": s["rms_error_a"], "RMS error (% FS)": s["rms_error_pct_fs"],
        "thesis (% FS)": t["rms_error_pct_fs"], "coefficient a": s["regression_coefficient"],
        "thesis a": f"{low:g}-{high:g}", "corrected (% FS)": s["rms_error_corrected_pct_fs"],
        "thesis corrected (% FS)": t["rms_error_corrected_pct_fs"], "corr(error, I)": s["error_current_correlation"],
        "error/I slope": s["error_current_slope"], "RMS current (A)": s["rms_current_a"],
    }
