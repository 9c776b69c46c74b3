"""The experiment contract: settings in, a typed result out, one registry entry per experiment.

An experiment is one module that declares

* a settings dataclass (:class:`rhex.settings.Settings`: every field with default, unit, range, source);
* ``run(params, settings, *, seed, progress) -> Result``, where ``params`` is the robot
  (:class:`rhex.params.RobotParams`; None for an experiment without one), ``seed`` seeds everything
  random, and ``progress(done, total)``, if given, is called as the work advances;
* a :class:`Result` subclass: ``to_json()`` (what ``--json`` prints and the JSON file holds), ``rows()``
  (its table), ``report()`` (the text a terminal shows), ``write(out)`` (its data files) and
  ``figures(out)``;
* ``EXPERIMENT = register(Experiment(...))``: its command name, help and defaults.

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
    """The result of one simulation: its log and summary (the JSON), what ran, and, once written, its folder;
    files: ``timeseries.csv`` and ``run.json`` (:func:`rhex.simulation.record.write_run`). ``experiment``
    names the registry entry its record cites when no driver recorded it."""

    log: Any                 # rhex.simulation.RunLog
    summary: dict[str, Any]
    settings: Settings
    params: Any              # rhex.params.RobotParams
    seed: int
    folder: Path | None = None

    experiment: ClassVar[str] = ""

    def to_json(self) -> dict[str, Any]:
        return self.summary

    def write(self, out: Path | None) -> list[Path]:
        from rhex.simulation.provenance import run_record
        from rhex.simulation.record import write_run

        record = self.provenance or run_record(self.params, seed=self.seed, experiment=self.experiment,
                                               settings=self.settings.to_dict())
        write_run(out, self.log, record, summary=self.summary)
        self.folder = out
        return [out / "timeseries.csv", out / "run.json"]


# The exit statuses every command shares (a command may document a more specific meaning of 1 and 3).
EXIT_CODES = {
    0: "the experiment ran and measured what it measures",
    1: "a simulation stopped early (its partial log is kept), or the run could not be measured",
    2: "bad input (nothing is written)",
    3: "the experiment ran, and what it tests failed (e.g. the steady gait fell)",
    130: "interrupted (Ctrl-C)",
}


@dataclass(frozen=True)
class Experiment:
    """A registry entry: how to run an experiment and present it as a command.

    ``name`` is the command (two words for a command of a group, "drive pwm"); ``settings`` the settings
    class; ``run`` as in the module docstring; ``robot``: it runs a robot (the command takes --params,
    --set and, with a ``legs`` default, --legs); ``seed``: it takes --seed; ``out``: the default output
    folder ("" for an experiment whose outputs are the files its settings name); ``progress``: the unit
    of its progress bar; ``epilog``: extra help text (e.g. its exit statuses); ``partial_log``: it runs one
    simulation, whose log so far the command writes (marked incomplete) when Ctrl-C stops it."""

    name: str
    help: str
    description: str
    settings: type[Settings]
    run: Callable[..., Result]
    robot: bool = True
    legs: str | None = None
    seed: bool = True
    out: str = ""
    progress: str = "run"
    epilog: str = ""
    partial_log: bool = False

    def __post_init__(self) -> None:
        if self.robot is False and self.legs is not None:
            raise ValueError(f"experiment {self.name}: a leg set needs a robot")


# command name -> module; each module registers its experiment when imported (Playground's registry).
MODULES = {
    "params show": "rhex.experiments.params_table",
    "simulate": "rhex.experiments.simulate",
    "drop-test": "rhex.experiments.drop_test",
    "drive pwm": "rhex.experiments.drive_design",
    "drive filter": "rhex.experiments.drive_design",
    "drive heatsink": "rhex.experiments.drive_design",
    "slip": "rhex.experiments.slip_model",
    "pronk": "rhex.experiments.pronk",
    "return-map": "rhex.experiments.return_map",
    "speed-trials": "rhex.experiments.speed_trials",
    "surfaces": "rhex.experiments.surfaces",
    "gyro calibrate": "rhex.experiments.gyro_tools",
    "gyro integrate": "rhex.experiments.gyro_tools",
    "gyro presets": "rhex.experiments.gyro_tools",
    "current validate": "rhex.experiments.current_validation",
    "walk": "rhex.experiments.walking",
    "walk-sweep": "rhex.experiments.walking",
    "energetics": "rhex.experiments.energetics",
    "pitch-drop": "rhex.experiments.pitch_drop",
    "attitude-trials": "rhex.experiments.attitude_trials",
    "pitch-pronk": "rhex.experiments.pitch_pronking",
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
    checks the settings (:meth:`rhex.settings.Settings.validate`, and ``check_robot``) before it runs."""
    function = experiment.run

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
        importlib.import_module(MODULES[name])
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"no experiment {name!r}; known: {', '.join(names())}") from None
