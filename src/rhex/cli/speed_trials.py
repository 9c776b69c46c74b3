"""``rhex speed-trials`` and ``rhex surfaces``: Table 6's timed 2 m runs, and the same gait on §4.7's floors."""

from __future__ import annotations

import argparse

from rhex.cli.common import (add_legs_option, add_model_option, add_run_options, add_trial_options, check_out_dir,
                             check_trials, params_from_args, progress_bar)
from rhex.cli.gait_options import add_gait_option, gait_from_args
from rhex.cli.output import dumps_json, format_table, write_csv
from rhex.experiments.statistics import mean_std
from rhex.experiments.speed_trials import TrialSettings, speed_trials
from rhex.files import write_text
from rhex.model.surfaces import SURFACES

COLUMNS = ["run", "success", "elapsed_s", "speed_mps", "power_w", "distance_m", "specific_resistance",
           "stance_time_ms", "flight_time_ms", "failure", "startup_failure"]
SURFACE_COLUMNS = ["surface", "runs", "successes", "success_rate", "timed_runs", "speed_mps", "power_w",
                   "specific_resistance", "ground_clearance_mm"]


def register(subparsers: argparse._SubParsersAction) -> None:
    trials = subparsers.add_parser(
        "speed-trials", help="time pronking runs across two lines 2 m apart (Table 6)",
        description="Pronking runs across two lines 2 m apart (§4.6, Table 6), with small seeded variations of the "
                    "initial state; per run: elapsed time, mean speed, mean electrical power, specific resistance; "
                    "statistics over the successful runs and the SLIP model's predictions beside them.")
    _common(trials, "runs/speed-trials")
    trials.set_defaults(func=run_trials)
    surfaces = subparsers.add_parser(
        "surfaces", help="the same pronking gait on linoleum, tile, carpet and snow (§4.7)",
        description="Speed trials of the Table 7 gait on each floor preset (§4.7): success rate, speed and ground "
                    "clearance per surface.")
    _common(surfaces, "runs/surfaces")
    surfaces.set_defaults(func=run_surfaces, runs=10)


def _common(parser: argparse.ArgumentParser, out: str) -> None:
    add_trial_options(parser, runs=25, runs_help="number of runs (default 25 for speed-trials, 10 per surface)")
    add_model_option(parser)
    add_gait_option(parser)
    add_legs_option(parser)
    add_run_options(parser, default_out=out)


def _settings(args: argparse.Namespace) -> TrialSettings:
    check_trials(args)
    return TrialSettings(runs=args.runs, timeout=args.timeout, seed=args.seed)


def run_trials(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    front, back = gait_from_args(args.gait)
    settings = _settings(args)
    check_out_dir(args.out).start()
    with progress_bar(args.runs, "speed trials", "run") as bar:
        result = speed_trials(params, settings, kind=args.model, front=front, back=back, progress=lambda i: bar.update(1))
    write_csv(args.out / "speed_trials.csv", result["trials"], COLUMNS)
    write_text(args.out / "speed_trials.json", dumps_json(result) + "\n")
    if args.json:
        print(dumps_json(result))
        return 0
    print(format_table(result["trials"], COLUMNS, title="Speed trials (Table 6): 2 m between the lines"))
    s, pw, e = result["speed_mps"], result["power_w"], result["specific_resistance"]
    print(f"{result['successes']} of {result['runs']} runs succeeded; speed {s['mean']:.3f} +- {s['std']:.3f} m/s, "
          f"power {pw['mean']:.1f} +- {pw['std']:.1f} W, specific resistance {e['mean']:.2f} +- {e['std']:.2f} "
          f"(Table 6: 20 of 25, 0.97 m/s, 140 W, 1.85)")
    a = result["all_timed_runs"]
    print(f"over all {a['runs']} runs that reached the second line: speed {a['speed_mps']['mean']:.3f} m/s, "
          f"power {a['power_w']['mean']:.1f} W, specific resistance {a['specific_resistance']['mean']:.2f}")
    rows = [{"quantity": k, "model": v.get("model"), "measured": v.get("measured", v.get("commanded_front"))}
            for k, v in result["slip_model"].items()]
    print(format_table(rows, ["quantity", "model", "measured"], title="SLIP model (Eq. 20-23) beside the measurements"))
    return 0


def run_surfaces(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    front, back = gait_from_args(args.gait)
    settings = _settings(args)
    check_out_dir(args.out).start()
    rows = []
    with progress_bar(args.runs * len(SURFACES), "surfaces", "run") as bar:
        for name in SURFACES:
            result = speed_trials(params.with_overrides({"ground.surface": name}), settings, kind=args.model,
                                  front=front, back=back, progress=lambda i: bar.update(1))
            timed = [t for t in result["trials"] if "elapsed_s" in t]       # reached the second line, stubs or not

            def mean(key: str, scale: float = 1.0) -> float:
                return mean_std(t[key] * scale for t in timed)["mean"]

            rows.append({"surface": name, "runs": result["runs"], "successes": result["successes"],
                         "success_rate": result["successes"] / result["runs"], "timed_runs": len(timed),
                         "speed_mps": mean("speed_mps"), "power_w": mean("power_w"),
                         "specific_resistance": mean("specific_resistance"),
                         "ground_clearance_mm": mean("ground_clearance_m", 1e3),
                         "failures": sorted({t["failure"].split(" at t")[0] for t in result["trials"] if t["failure"]})})
    write_csv(args.out / "surfaces.csv", rows, SURFACE_COLUMNS)
    payload = {"surfaces": rows, "settings": {"runs": args.runs, "model": args.model, "seed": args.seed}}
    write_text(args.out / "surfaces.json", dumps_json(payload) + "\n")
    if args.json:
        print(dumps_json(payload))
        return 0
    print(format_table(rows, SURFACE_COLUMNS, title="Pronking on the §4.7 surfaces (speed, power, ε and clearance over "
                                                    "the runs that reached the second line)"))
    return 0
