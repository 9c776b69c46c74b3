"""The Table 7 gait on §4.7's floors: the speed trials on linoleum, tile, carpet and snow.

The thesis tried the open-loop pronk on carpet, tile and snow-covered paving stones besides the
linoleum of its speed trials, and reports only what it saw (§4.7): tile like linoleum, carpet
with more ground clearance, less stability and lower speed, snow dragging the legs. Each floor
preset (:data:`rhex.model.surfaces.SURFACES`) gets the same seeded speed trials
(:mod:`rhex.experiments.speed_trials`); per floor: the success rate, and the speed, power,
specific resistance (§4.8) and ground clearance over the runs that reached the second line
(stubs or not), and the kinds of failure seen (:attr:`rhex.experiments.speed_trials.TimedRun.failure_kind`).
"""

from __future__ import annotations

from dataclasses import dataclass

from rhex.experiments.contract import Experiment, Progress, Result, level_floor_only, register
from rhex.experiments.speed_trials import SpeedTrials, SpeedTrialSettings, reached_second_line, speed_trials
from rhex.experiments.statistics import mean_std
from rhex.model.surfaces import SURFACES
from rhex.params import RobotParams
from rhex.errors import InputError
from rhex.settings import Namer, setting


@dataclass(frozen=True)
class SurfaceSettings(SpeedTrialSettings):
    """The speed trials' settings, with fewer runs per floor."""

    runs: int = setting(10, "", "number of runs per surface", low=1, low_open=False, high=1000)

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        super().check_robot(params, name)
        level_floor_only(params, "the §4.7 floors are flat")
        if params.ground.surface != "linoleum" or params.ground.friction is not None:
            raise InputError("ground.surface and ground.friction: each floor sets its own; allowed: the defaults")


def surfaces(params: RobotParams, settings: SurfaceSettings = SurfaceSettings(), *, seed: int = 0,
             progress: Progress | None = None, workers: int = 1) -> Surfaces:
    """The speed trials on every floor preset, each with the same seed (each floor's runs as batches on
    ``workers`` threads)."""
    total = settings.runs * len(SURFACES)
    trials = {}
    for k, name in enumerate(SURFACES):
        done = k * settings.runs
        trials[name] = speed_trials(params.with_overrides({"ground.surface": name}), settings, seed=seed,
                                    progress=None if progress is None else lambda i, _, done=done: progress(done + i, total),
                                    workers=workers)
    return Surfaces(trials, settings, seed)


def surface_row(name: str, trials: SpeedTrials) -> dict:
    """One floor's row: runs, successes and their rate, the means over the runs that reached the second line,
    and the failures' kinds, sorted."""
    timed = reached_second_line(trials.trials)

    def mean(key: str, scale: float = 1.0) -> float:
        return mean_std(t[key] * scale for t in timed)["mean"]

    runs, successes = trials.statistics["runs"], trials.statistics["successes"]
    return {"surface": name, "runs": runs, "successes": successes, "success_rate": successes / runs,
            "timed_runs": len(timed), "speed_mps": mean("speed_mps"), "power_w": mean("power_w"),
            "specific_resistance": mean("specific_resistance"), "ground_clearance_mm": mean("ground_clearance_m", 1e3),
            "failures": sorted({kind for kind in trials.failure_kinds if kind})}


@dataclass
class Surfaces(Result):
    """Each floor's speed trials (``trials``: surface name -> :class:`SpeedTrials`) and their rows."""

    trials: dict[str, SpeedTrials]
    settings: SurfaceSettings
    seed: int

    stem = "surfaces"
    title = "Pronking on the §4.7 surfaces (speed, power, ε and clearance over the runs that reached the second line)"
    columns = ("surface", "runs", "successes", "success_rate", "timed_runs", "speed_mps", "power_w",
               "specific_resistance", "ground_clearance_mm")

    def rows(self) -> list[dict]:
        return [surface_row(name, trials) for name, trials in self.trials.items()]

    def to_json(self) -> dict:
        return {"surfaces": self.rows(), "settings": {"runs": self.settings.runs, "model": self.settings.model,
                                                      "seed": self.seed}}


EXPERIMENT = register(Experiment(
    name="surfaces",
    description="Speed trials of the Table 7 gait on each floor preset (§4.7): success rate, speed and ground "
                "clearance per surface.",
    settings=SurfaceSettings, run=surfaces, legs="four-bar", out="runs/surfaces", progress="run",
    batched=True))
