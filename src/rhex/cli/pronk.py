"""``rhex pronk``: one pronking run with its log, gait figures (Fig. 40-42, 45, 46) and summary."""

from __future__ import annotations

import argparse
import sys

from rhex.cli.common import (add_legs_option, add_model_option, add_run_options, check_out_dir, check_window,
                             exit_status, keep_interrupted, params_from_args, progress_bar)
from rhex.cli.gait_options import add_gait_option, gait_from_args
from rhex.cli.output import dumps_json, format_table
from rhex.control.pronk import STATES, PronkController
from rhex.experiments import figures
from rhex.experiments.gait import SETTLE_HOPS, StartUp, gait_summary
from rhex.experiments.stance_energy import stance_energy
from rhex.experiments.touchdown_eval import touchdown_performance
from rhex.simulation import Simulation
from rhex.simulation.record import write_run

SETTLE_S = 2.5   # s: the longest start-up (gait.StartUp; chosen: a dozen hops; they settle 1.2-2.0 s after --start)
MEASURE_S = 1.0  # s of pronking at least to measure (chosen: about five hops)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "pronk", help="pronk with the Table 7 gait; print speed, power, specific resistance and stance time",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Start standing, pronk (open-loop controller of §4.5, Table 7 gait) and optionally stop back to\n"
                    "standing; write timeseries.csv, run.json and the figures of Fig. 40, 41, 42/45 and 46.\n\n"
                    f"The summary is of the steady gait. The start-up, from --start until the hops settle ({SETTLE_HOPS}\n"
                    f"clean hops in a row: spring-mass stances, no toe stub, no fall; at most {SETTLE_S:g} s), is\n"
                    "reported on its own with its toe stubs, falls and missed touchdowns; the failure line names\n"
                    "a failure of the steady gait only.",
        epilog="exit status:\n"
               "  0    the steady gait did not fail\n"
               "  1    the simulation stopped early (diverged; its partial log is kept), or the run could\n"
               "       not be measured\n"
               "  2    bad input (nothing is written)\n"
               "  3    the steady gait failed: a fall or toe stub after the start-up, or no hops at all\n"
               "  130  interrupted (Ctrl-C)")
    add_model_option(parser)
    parser.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time, s (default 10)")
    parser.add_argument("--start", type=float, default=0.2, metavar="S", help="start pronking at this time, s (default 0.2)")
    parser.add_argument("--stop", type=float, default=None, metavar="S", help="stop pronking at this time and stand, s")
    add_gait_option(parser)
    add_legs_option(parser)
    add_run_options(parser, default_out="runs/pronk")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    front, back = gait_from_args(args.gait)
    check_window(args.duration, args.start, args.stop, maximum=3600.0, needed=SETTLE_S + MEASURE_S,
                 why=f"{SETTLE_S:g} s of start-up and {MEASURE_S:g} s to measure")
    out = check_out_dir(args.out)
    sim = Simulation(params, args.model, seed=args.seed)
    controller = PronkController(params, front, back, start_time=args.start, stop_time=args.stop)
    out.start()
    record = {"controller": "pronk", "gait": {"front": front.__dict__, "back": back.__dict__},
              "start_s": args.start, "stop_s": args.stop}
    with progress_bar(args.duration, "pronk", "s") as bar:
        log = keep_interrupted(lambda: sim.run(controller, args.duration, progress=lambda t: bar.update(t - bar.n)),
                               lambda partial: write_run(args.out, partial, params, seed=args.seed, summary=None,
                                                         **record), args.out)
    startup = StartUp.of(log, args.start, cap=SETTLE_S, end=args.stop)
    summary = gait_summary(log, end=args.stop, startup=startup)
    summary["touchdown_detection"] = touchdown_performance(log, start=startup.end)
    summary["stance_energy"] = stance_energy(log, start=startup.end)
    write_run(args.out, log, params, seed=args.seed, summary=summary, **record)
    figures.leg_trajectory(log, args.out / "leg1_trajectory.png", leg=1, state_names=STATES)
    figures.electrical(log, args.out / "electrical.png")
    figures.vertical_orbit(log, args.out / "vertical_orbit.png", start=startup.end)
    figures.horizontal_motion(log, args.out / "horizontal_motion.png")
    if args.json:
        print(dumps_json(summary))
    else:
        hopped = summary["hops"] > 0
        rows = [
            {"quantity": "mean speed", "value": summary["speed_mps"], "unit": "m/s"},
            {"quantity": "mean electrical power", "value": summary["power_w"], "unit": "W"},
            {"quantity": "specific resistance", "value": summary["specific_resistance"], "unit": "1"},
            {"quantity": "stance time", "value": summary["stance_time_ms"]["mean"] if hopped else NO_HOPS_CELL, "unit": "ms"},
            {"quantity": "flight time", "value": summary["flight_time_ms"]["mean"] if hopped else NO_HOPS_CELL, "unit": "ms"},
            {"quantity": "hops", "value": summary["hops"], "unit": ""},
            {"quantity": "pitch min / max", "value": f"{summary['pitch_deg']['min']:.1f} / {summary['pitch_deg']['max']:.1f}", "unit": "deg"},
        ]
        td = summary["touchdown_detection"]
        rows += [
            {"quantity": "touchdown detection latency, median / 95 %", "unit": "ms",
             "value": _pair(td["latency_ms"]["median"], td["latency_ms"]["p95"]) if hopped else NO_HOPS_CELL},
            {"quantity": "missed / false touchdowns", "unit": "per 100 hops",
             "value": _pair(td["missed_per_100_hops"], td["false_per_100_hops"]) if hopped else NO_HOPS_CELL},
        ]
        se = summary["stance_energy"]
        if se["stances"]:
            rows.append({"quantity": "per stance: hip work / damping / other losses", "unit": "J",
                         "value": f"{se['hip_work_j']['mean']:.2f} / {se['damping_loss_j']['mean']:.2f} / "
                                  f"{se['other_losses_j']['mean']:.2f}"})
            rows.append({"quantity": "vertical speed at touchdown / liftoff", "unit": "m/s",
                         "value": f"{se['touchdown_vertical_speed_mps']['mean']:.2f} / "
                                  f"{se['liftoff_vertical_speed_mps']['mean']:.2f}"})
        if "roll_deg" in summary:
            rows += [
                {"quantity": "roll min / max", "value": f"{summary['roll_deg']['min']:.1f} / {summary['roll_deg']['max']:.1f}", "unit": "deg"},
                {"quantity": "yaw drift", "value": summary["yaw_drift_deg_per_s"], "unit": "deg/s"},
                {"quantity": "sideways drift", "value": summary["lateral_drift_m"], "unit": "m"},
            ]
        print(format_table(rows, ["quantity", "value", "unit"],
                           title=f"rhex pronk: {args.model} model, {summary['window_s']:.1f} s after start-up"))
        print(_startup_line(summary["startup"]))
        stubs = summary["toe_stubs"]
        print(f"failure: {summary['failure'] or 'none'} ({stubs} toe stub{'' if stubs == 1 else 's'} after the start-up)")
        if not hopped and summary["failure"] != summary["note"]:
            print(summary["note"])
        print(f"wrote {args.out}/timeseries.csv, run.json and 4 figures")
    status = exit_status(log, args.out)
    if status == 0 and summary["failure"]:
        print(f"rhex: the steady gait failed: {summary['failure']}", file=sys.stderr)
        return 3
    return status


NO_HOPS_CELL = "no hops"   # a table cell where there is nothing to average


def _pair(a: float | None, b: float | None) -> str:
    """``"a / b"`` to 0.1, ``-`` for a value that is None (nothing to average)."""
    return " / ".join("-" if v is None else f"{v:.1f}" for v in (a, b))


def _startup_line(startup: dict) -> str:
    """One line: how long the start-up lasted, how it ended, and its events."""
    how = "the hops settled" if startup["settled"] else f"cut at {SETTLE_S:g} s: the hops did not settle"
    counts = [f"{startup[key]} {name}{'' if startup[key] == 1 else 's'}"
              for key, name in (("toe_stubs", "toe stub"), ("falls", "fall"), ("missed_touchdowns", "missed touchdown"))]
    first = {}
    for e in startup["events"]:
        first.setdefault(e["event"], e["time_s"])
    when = ", ".join(f"first {event} at t = {t:.3f} s" for event, t in first.items())
    return (f"start-up: {startup['duration_s']:.2f} s to t = {startup['end_s']:.3f} s ({how}): "
            f"{', '.join(counts)}{'; ' + when if when else ''}")
