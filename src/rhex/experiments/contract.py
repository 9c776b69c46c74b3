"""The experiment contract: settings in, a typed result out, one registry entry per experiment.

An experiment is one module that declares

* a settings dataclass (:class:`rhex.settings.Settings`: every field with default, unit, range, source);
* ``run(params, settings, *, seed, progress) -> Result``, where ``params`` is the robot
  (:class:`rhex.params.RobotParams`; None for an experiment without one), ``seed`` seeds everything
  random, and ``progress(done, total)``, if given, is called as the work advances (a batched experiment's
  ``run`` also takes ``workers``, the number of threads, with a default);
* a :class:`Result` subclass: ``to_json()`` (what ``--json`` prints and the JSON file holds), ``rows()``
  (its table), ``report()`` (the text a terminal shows), ``write(out)`` (its data files) and
  ``figures(out)``;
* ``EXPERIMENT = register(Experiment(...))``: its command name and defaults;

and :data:`MODULES` names its module and the command's one-line help (read without importing the module).

The command line (:mod:`rhex.cli.driver`) turns each registered experiment into a command; code calls
``load(name).run(...)``, or the module's ``run`` directly.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from rhex import files
from rhex.errors import InputError
from rhex.jsonable import dumps_json
from rhex.settings import Namer, Settings
from rhex.tables import format_table, write_csv

Progress = Callable[[float, float], None]


class Result:
    """Base of an experiment's result. ``stem`` names its files (``stem.csv``, ``stem.json``); ``title`` and
    ``columns`` describe the table of :meth:`rows`."""

    stem: ClassVar[str] = ""
    title: ClassVar[str] = ""
    columns: ClassVar[tuple[str, ...]] = ()
    provenance: dict[str, Any] | None = None    # what ran (rhex.simulation.provenance); the JSON file's "run"

    def to_json(self) -> dict[str, Any] | list[Any]:
        raise NotImplementedError

    def rows(self) -> list[dict[str, Any]]:
        return []

    def report(self) -> str:
        """What a terminal shows: the table, and whatever lines the experiment adds below it."""
        return format_table(self.rows(), self.columns, title=self.title)

    def write(self, out: Path | None) -> list[Path]:
        """Write the data files into the folder ``out`` (atomically each; None: an experiment without an output
        folder, which writes the files its settings name, if any); return their paths."""
        if out is None:
            return []
        written = []
        if self.columns:
            write_csv(out / f"{self.stem}.csv", self.rows(), self.columns)
            written.append(out / f"{self.stem}.csv")
        record = self.to_json() if self.provenance is None else {**self.to_json(), "run": self.provenance}
        files.write_text(out / f"{self.stem}.json", dumps_json(record) + "\n")
        return [*written, out / f"{self.stem}.json"]

    def figures(self, out: Path | None) -> list[Path]:
        """Draw the figures into the folder ``out`` (None as for :meth:`write`); return their paths."""
        return []

    def status(self) -> tuple[int, str | None]:
        """The command's exit status and, if not 0, one line saying why (see :data:`EXIT_CODES`)."""
        return 0, None


@dataclass
class SimulationRun(Result):
    """The result of one simulation: its log and summary (the JSON), what ran, and, once written, its folder and
    log file; files: the log, ``timeseries.parquet`` or ``timeseries.csv`` as the settings' ``format`` and
    ``log_every`` say, and ``run.json`` (:func:`rhex.simulation.record.write_run`). ``experiment`` names the
    registry entry its record cites when no driver recorded it."""

    log: Any                 # rhex.simulation.RunLog
    summary: dict[str, Any]
    settings: Settings
    params: Any              # rhex.params.RobotParams
    seed: int
    folder: Path | None = None
    log_file: Path | None = None

    experiment: ClassVar[str] = ""

    def to_json(self) -> dict[str, Any]:
        return self.summary

    def write(self, out: Path | None) -> list[Path]:
        from rhex.simulation.provenance import run_record
        from rhex.simulation.record import write_run

        record = self.provenance or run_record(self.params, seed=self.seed, experiment=self.experiment,
                                               settings=self.settings.to_dict())
        self.log_file = write_run(out, self.log, record, summary=self.summary)
        self.folder = out
        return [self.log_file, out / "run.json"]


# The exit statuses every command shares (a command may document a more specific meaning of 1 and 3).
def level_floor_only(params: Any, why: str) -> None:
    """InputError if ``params`` name a terrain other than flat, which the experiment would not use (``why``)."""
    if params.ground.terrain != "flat":
        raise InputError(f"ground.terrain = {params.ground.terrain!r} (--terrain): {why}; allowed: flat (the default)")


EXIT_CODES = {
    0: "the experiment ran and measured what it measures",
    1: "a simulation stopped early (its partial log is kept), or the run could not be measured",
    2: "bad input (nothing is written)",
    3: "the experiment ran, and what it tests failed (e.g. the steady gait fell)",
    130: "interrupted (Ctrl-C)",
}


@dataclass(frozen=True, kw_only=True)
class Experiment:
    """A registry entry: how to run an experiment and present it as a command.

    ``name`` is the command (two words for a command of a group, "drive pwm"); ``help`` its one-line help
    (for a built-in experiment, taken from :data:`MODULES`); ``settings`` the settings class; ``run`` as in
    the module docstring; ``robot``: it runs a robot (the command takes --params, --set and, with a ``legs``
    default, --legs); ``seed``: it takes --seed; ``out``: the default output folder ("" for an experiment
    whose outputs are the files its settings name); ``progress``: the unit of its progress bar; ``epilog``:
    extra help text (e.g. its exit statuses); ``partial_log``: it runs one simulation (its result a
    :class:`SimulationRun`), whose log so far the command writes (marked incomplete) when Ctrl-C stops it, and
    whose command takes --video (the log rendered beside it, :mod:`rhex.viewing.video`); ``batched``: it runs
    its simulations as batches, on ``run(..., workers=N)`` threads (the command takes --workers)."""

    name: str
    description: str
    settings: type[Settings]
    run: Callable[..., Result]
    help: str = ""
    robot: bool = True
    legs: str | None = None
    seed: bool = True
    out: str = ""
    progress: str = "run"
    epilog: str = ""
    partial_log: bool = False
    batched: bool = False

    def __post_init__(self) -> None:
        if self.robot is False and self.legs is not None:
            raise ValueError(f"experiment {self.name}: a leg set needs a robot")


# command name -> (module, the command's one-line help); each module registers its experiment when imported
# (Playground's registry), and the command line lists the commands without importing any.
MODULES = {
    "params show": ("rhex.experiments.params_table",
                    "print every parameter with its value, unit, allowed range and source"),
    "simulate": ("rhex.experiments.simulate", "run a controller and write timeseries.csv, run.json and figures"),
    "drop-test": ("rhex.experiments.drop_test",
                  "drop the robot with legs held still and measure the stance time (Table 8)"),
    "drive pwm": ("rhex.experiments.drive_design",
                  "mean/RMS bridge voltage and bare-motor ripple vs duty, unipolar and locked anti-phase"),
    "drive filter": ("rhex.experiments.drive_design",
                     "motor ripple current and zero-torque power with and without LC filters (Eq. 11, 12, Table 2)"),
    "drive heatsink": ("rhex.experiments.drive_design",
                       "required heat-sink resistance (Eq. 13) and reduction of sink tests (Table 3)"),
    "slip": ("rhex.experiments.slip_model",
             "SLIP-model predictions: stance and flight time, touchdown angle, top speed (Eq. 20-23)"),
    "pronk": ("rhex.experiments.pronk",
              "pronk with the Table 7 gait; print speed, power, specific resistance and stance time"),
    "return-map": ("rhex.experiments.return_map",
                   "one pronking stance from a chosen touchdown per leg damping and spring tilt: liftoff state and "
                   "vertical restitution"),
    "speed-trials": ("rhex.experiments.speed_trials", "time pronking runs across two lines 2 m apart (Table 6)"),
    "stability": ("rhex.experiments.stability",
                  "the pronk's stride map: fixed point, Floquet multipliers, basin, hops to failure, step recovery"),
    "surfaces": ("rhex.experiments.surfaces", "the same pronking gait on linoleum, tile, carpet and snow (§4.7)"),
    "gyro calibrate": ("rhex.experiments.gyro_tools",
                       "sweep a simulated gyro on the rotary stage and fit its error polynomials (§3.6)"),
    "gyro integrate": ("rhex.experiments.gyro_tools", "integrate a gyro log (CSV) to roll, pitch and yaw (§3.4)"),
    "gyro presets": ("rhex.experiments.gyro_tools", "list the Table 4 gyro presets"),
    "current validate": ("rhex.experiments.current_validation",
                         "walk and pronk, compare Eq. 10 with a Hall sensor: RMS error, regression, Fig. 8-12"),
    "walk": ("rhex.experiments.walking",
             "walk the alternating tripod (3D model); print speed, power, specific resistance, duty factors"),
    "walk-sweep": ("rhex.experiments.walking",
                   "walk a grid of periods x stance sweeps; find the fastest statically stable walk (§1.4)"),
    "energetics": ("rhex.experiments.energetics", "specific resistance against speed, walking and pronking (Fig. 44)"),
    "pitch-drop": ("rhex.experiments.pitch_drop",
                   "drop the robot level and control its pitch in stance (§5.4, Fig. 52-58)"),
    "attitude-trials": ("rhex.experiments.attitude_trials",
                        "§3.7's attitude trials (Table 5) for each gyro: uncalibrated, calibrated, fused"),
    "pitch-pronk": ("rhex.experiments.pitch_pronking",
                    "speed trials with pitch feedback in the pronk: none, kinematic, plane (§5.5)"),
    "robustness": ("rhex.experiments.robustness",
                   "the pronk's successes on floors, legs, pushes, steps, slopes and rough ground (§4.8)"),
    "optimize": ("rhex.experiments.optimize",
                 "a resumable search over the pronk's gait and gains, on a process pool or a Ray cluster"),
    "video": ("rhex.viewing.video", "render a run's log as an MP4 video: side view, toes on the ground, time, speed, "
                                    "controller states"),
    "report": ("rhex.viewing.report", "write one self-contained HTML page of an output folder: its summary beside the "
                                      "thesis's numbers, figures, video, parameters and settings"),
}

# what each group of two-word commands is about (its help line)
GROUPS = {
    "params": "the robot's parameters: values, units, allowed ranges and sources",
    "drive": "the SA60 drive's design calculations (§2.4): PWM ripple, LC filter, heat sink",
    "gyro": "gyros: calibrate on the rotary stage (§3.6), integrate a log (§3.4), the Table 4 presets",
    "current": "motor-current model validation: Eq. 10 against a simulated Hall sensor (§2.3)",
}

_REGISTRY: dict[str, Experiment] = {}


def register(experiment: Experiment) -> Experiment:
    """Add an experiment to the registry (a module calls this at import); return the entry, whose ``run``
    checks the settings (:meth:`rhex.settings.Settings.validate`, and ``check_robot``) before it runs, and
    whose help line is its :data:`MODULES` entry's (an experiment that gives one too must give the same)."""
    function = experiment.run
    if experiment.name in MODULES:
        listed = MODULES[experiment.name][1]
        if experiment.help not in ("", listed):
            raise ValueError(f"experiment {experiment.name}: help {experiment.help!r} is not the one in "
                             f"contract.MODULES, {listed!r}")
        experiment = dataclasses.replace(experiment, help=listed)

    @functools.wraps(function)
    def run(params: Any, settings: Settings, **kwargs: Any) -> Result:
        settings.validate()
        if params is not None:
            settings.check_robot(params, Namer(type(settings), cli=False))
        return function(params, settings, **kwargs)

    entry = dataclasses.replace(experiment, run=run)
    _REGISTRY[experiment.name] = entry
    return entry


def names() -> list[str]:
    """Every experiment's command name: the built-in ones, then any registered at run time."""
    return list(dict.fromkeys([*MODULES, *_REGISTRY]))


def help_line(name: str) -> str:
    """A command's one-line help: its :data:`MODULES` entry's, read without importing the module (or, for an
    experiment registered at run time, its own)."""
    return MODULES[name][1] if name in MODULES else load(name).help


def rerun(path: Path, *, progress: Progress | None = None) -> Result:
    """Run again what a JSON file records (a result's file, under its "run" key, or a run.json): the same
    experiment, robot parameters, settings and seed, hence the same result."""
    from rhex.params import RobotParams

    record = json.loads(Path(path).read_text())
    ran = record.get("run", record)
    experiment = load(ran["experiment"])
    params = None if ran.get("params") is None else RobotParams.from_dict(ran["params"])
    settings = experiment.settings.from_dict(ran["settings"], where=f"{path}: ")
    return experiment.run(params, settings, seed=ran["seed"], progress=progress)


def load(name: str) -> Experiment:
    """The experiment registered as ``name`` (importing its module on first use)."""
    if name not in _REGISTRY and name in MODULES:
        importlib.import_module(MODULES[name][0])
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"no experiment {name!r}; known: {', '.join(names())}") from None
