"""One run of a controller on the sagittal (§4.9) or 3D model: its log, record, figures of merit and figures.

The stand controller holds every hip at one angle through the PD servo (§4.4); the run's log is
written as ``timeseries.parquet`` (or ``timeseries.csv``: the settings' ``format``; every ``log_every``-th
row), its record (parameters, seed, versions, git revision, the log file, summary) as ``run.json``, and its
body motion, leg angles and electrical power as figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from rhex.control import HoldPosture
from rhex.experiments.contract import Experiment, Progress, SimulationRun, register
from rhex.experiments.summary import run_summary
from rhex.model import MODEL_KINDS
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import Simulation
from rhex.simulation.log_file import file_name, format_setting, log_every_setting
from rhex.simulation.pushes import push_setting, pushes_of

CONTROLLERS = {"stand": "hold every hip at --leg-angle (PD servo)"}


@dataclass(frozen=True)
class SimulateSettings(Settings):
    """What runs, on which model, for how long."""

    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    controller: str = setting("stand", "", "; ".join(f"{k}: {v}" for k, v in CONTROLLERS.items()),
                              choices=tuple(sorted(CONTROLLERS)))
    duration: float = setting(5.0, "s", "simulated time", high=3600.0, metavar="S")
    leg_angle: float = setting(0.0, "rad", "stand: hip angle to hold, from straight down", edge="deg",
                               low=-math.radians(60), low_open=False, high=math.radians(60))
    format: str = format_setting()
    log_every: int = log_every_setting()
    push: tuple[str, ...] = push_setting()

    def check(self, name: Namer) -> None:
        pushes_of(self.push, name.of("push"), duration=self.duration, planar=self.model == "sagittal")


@dataclass
class SimulateResult(SimulationRun):
    """The run's log and its figures of merit (:func:`rhex.experiments.summary.run_summary`)."""

    settings: SimulateSettings
    experiment = "simulate"
    columns = ("quantity", "value")

    @property
    def title(self) -> str:
        return f"rhex simulate: {self.settings.model} model, {self.settings.controller} controller"

    def rows(self) -> list[dict]:
        return [{"quantity": k, "value": v} for k, v in self.summary.items()]

    def figures(self, out: Path | None) -> list[Path]:
        if out is None:
            return []
        from rhex.plotting import gait

        paths = [out / "body_motion.png", out / "leg_angles.png", out / "electrical.png"]
        for draw, path in zip((gait.body_motion, gait.leg_angles, gait.electrical), paths):
            draw(self.log, path)
        return paths

    def status(self) -> tuple[int, str | None]:
        if self.log.complete:
            return 0, None
        log = file_name("timeseries", self.settings.format)
        return 1, f"{self.log.failure}; the partial log ({log}, run.json) is marked incomplete"


def simulate(params: RobotParams, settings: SimulateSettings = SimulateSettings(), *, seed: int = 0,
             progress: Progress | None = None) -> SimulateResult:
    """Run the controller for ``settings.duration`` s; a run that stops early (diverged) keeps its partial log."""
    sim = Simulation(params, settings.model, seed=seed)
    controller = HoldPosture(settings.leg_angle)
    log = sim.run(controller, settings.duration, pushes=pushes_of(settings.push),
                  progress=None if progress is None else (lambda t: progress(t, settings.duration)))
    return SimulateResult(log, run_summary(log), settings, params, seed)


EXPERIMENT = register(Experiment(
    name="simulate",
    description="Run a controller on the RHex model at 1 kHz and write its log (timeseries.parquet, or "
                "timeseries.csv with --format csv), run.json (parameters, seed, versions, git revision, the log "
                "file, summary) and PNG figures to --out.",
    settings=SimulateSettings, run=simulate, out="runs/simulate", progress="s", partial_log=True,
    epilog="exit status 1: the simulation stopped early (diverged); its partial log is kept, marked incomplete"))
