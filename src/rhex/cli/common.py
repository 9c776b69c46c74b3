"""Options shared by the simulation commands: parameters, seed, output folder, progress bars."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from tqdm import tqdm

from rhex.cli.output import OutputFolder, output_path
from rhex.errors import InputError, RunInterrupted
from rhex.model import MODEL_KINDS
from rhex.params import LEG_SETS, RobotParams, load_params
from rhex.simulation import RunLog

T = TypeVar("T")


def add_param_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", type=Path, metavar="FILE", help="TOML file of parameter overrides ([leg] stiffness = 2000)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set leg.stiffness=2000 (repeatable; see 'rhex params show')")


def add_run_options(parser: argparse.ArgumentParser, *, default_out: str) -> None:
    add_param_options(parser)
    parser.add_argument("--seed", type=int, default=0, help="random seed for sensor noise and trial variations (default 0)")
    parser.add_argument("--out", type=output_path, default=Path(default_out), metavar="DIR",
                        help=f"output folder for logs, tables and figures (default {default_out}); a new or empty "
                             f"folder, or one rhex wrote, whose earlier files are replaced")
    parser.add_argument("--json", action="store_true", help="print the result as JSON instead of a table")


def add_model_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", choices=MODEL_KINDS, default="sagittal",
                        help="sagittal-plane (§4.9) or full 3D model (default sagittal)")


def exit_status(log: RunLog, out: Path) -> int:
    """0 for a complete run; 1, with one line saying why, for a run that stopped early (its log is kept)."""
    if log.complete:
        return 0
    print(f"rhex: {log.failure}; the partial log in {out} is marked incomplete", file=sys.stderr)
    return 1


def params_from_args(args: argparse.Namespace) -> RobotParams:
    """The parameters: the defaults, the --legs set where the command has one (else radial), then --params
    and --set; also checks --seed where the command has one."""
    if getattr(args, "seed", 0) < 0:
        raise InputError(f"--seed = {args.seed} is out of range; allowed: 0 or more")
    return load_params(args.params, args.sets, getattr(args, "legs", "radial"))


def add_legs_option(parser: argparse.ArgumentParser, default: str | None = "four-bar", *,
                    help: str | None = None) -> None:
    """``--legs``: RHex's leg set (params.LEG_SETS); the pronking commands default to the four-bar legs."""
    parser.add_argument("--legs", choices=list(LEG_SETS), default=default,
                        help=help or f"leg set: four-bar (RHex's pronking legs, ch. 6) or radial (Table 9 as read) "
                                     f"(default {default}); --params and --set apply on top")


def walk_and_pronk_params(args: argparse.Namespace) -> tuple[RobotParams, RobotParams]:
    """A command that walks and pronks: the walking runs' parameters (radial legs) and the pronking runs'
    (--legs), each after --params and --set."""
    return load_params(args.params, args.sets), params_from_args(args)


def add_trial_options(parser: argparse.ArgumentParser, *, runs: int, runs_help: str) -> None:
    """``--runs`` and ``--timeout`` of the timed pronking trials (speed trials, surfaces, pitch feedback)."""
    parser.add_argument("--runs", type=int, default=runs, help=runs_help)
    parser.add_argument("--timeout", type=float, default=20.0, metavar="S",
                        help="give up on a run this long after release, s (default 20)")


def check_trials(args: argparse.Namespace) -> None:
    if not 1 <= args.runs <= 1000:
        raise InputError(f"--runs = {args.runs} is out of range; allowed: 1 to 1000")
    if not (math.isfinite(args.timeout) and 2.0 <= args.timeout <= 600.0):
        raise InputError(f"--timeout = {args.timeout} s is out of range; allowed: 2 to 600 s")


def check_positive(name: str, value: float, *, maximum: float | None = None, unit: str = "") -> None:
    if not (math.isfinite(value) and value > 0 and (maximum is None or value <= maximum)):
        allowed = f"> 0{' and <= ' + format(maximum, 'g') if maximum is not None else ''} {unit}".strip()
        raise InputError(f"{name} = {value} {unit} is out of range; allowed: {allowed}".replace("  ", " "))


def check_window(duration: float, start: float, stop: float | None, *, maximum: float, needed: float = 0.0,
                 why: str = "") -> None:
    """A run of ``duration`` s that starts its gait at ``start`` and may stop it at ``stop`` (s), and runs the
    gait for at least ``needed`` s (``why``: what that time is for)."""
    check_positive("--duration", duration, maximum=maximum, unit="s")
    if not (math.isfinite(start) and 0.0 <= start < duration):
        raise InputError(f"--start = {start} s is out of range; allowed: 0 to below --duration")
    if stop is not None and not (math.isfinite(stop) and start < stop <= duration):
        raise InputError(f"--stop = {stop} s is out of range; allowed: after --start = {start} s, up to --duration")
    end, name = (duration, "--duration") if stop is None else (stop, "--stop")
    if end < start + needed:
        raise InputError(f"{name} = {end} s is too short: the gait needs at least {start + needed:.4g} s "
                         f"(--start, then {why})")


def check_out_dir(path: Path) -> OutputFolder:
    """The output folder, checked (see :class:`rhex.cli.output.OutputFolder`); ``start()`` it once every input
    check has passed."""
    return OutputFolder(path)


def keep_interrupted(run: Callable[[], T], keep: Callable[[RunLog], None], out: Path) -> T:
    """``run()``; on Ctrl-C in a simulation (:class:`RunInterrupted`) first ``keep(the partial log)`` (it
    writes the log, marked incomplete), then let the interrupt go on to the command line, which exits 130."""
    try:
        return run()
    except RunInterrupted as exc:
        keep(exc.log)
        exc.add_note(f"the partial log in {out} is marked incomplete")
        raise


def progress_bar(total: float, desc: str, unit: str) -> tqdm:
    """A progress bar on stderr, shown only on a terminal (stdout stays clean for --json)."""
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=None, leave=False,
                bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} {unit} [{elapsed}<{remaining}]")
