"""Robustness: the pronk on a fixed list of grounds, legs, pushes and courses (the thesis's future work, §4.8).

The thesis's open-loop gait "was consistent only for short runs of five to ten consecutive hops" off
linoleum (§4.8). Each case (``CASES``) runs ``runs`` seeded pronks (the speed trials' variations of the
start, :func:`rhex.experiments.speed_trials.trial_start`) for ``duration`` s. A run succeeds when it
pronks to its end, or to the end of the course, with no fall (a flip or the body on the ground, from
the start), no toe stub of the steady gait (after its start-up, :class:`rhex.experiments.gait.StartUp`)
and no stall (less than ``STALL_SPEED`` over the last ``STALL_WINDOW``): the speed trials' physical
criteria. Per case: the successes, the speed and specific resistance over the steady gait of the
successful runs, and the hops to failure of the failed ones. Each case sets its own ground: the
robot's parameters may not name a terrain; a ``ground.friction``, if set, is every case's floor's.
``cases`` runs only the cases with those keys; ``speed`` commands the closed loop's speed in every case that
commands none (1 m/s by default).

Controllers: ``table7``, the thesis's open-loop pronk (§4.5-4.6), and ``closed-loop``
(:mod:`rhex.control.closed_loop`, with the VG941-3D gyro fitted; it stands ``BIAS_REST`` s longer
before the gait starts, for the gyro's bias, and runs that much longer). A case that needs a command
the open-loop gait cannot take (a speed, a turn) runs only with the closed loop. The 3D cases also
report the heading the runs ended on (true, degrees).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rhex.control.closed_loop import ClosedLoopPronk, ClosedLoopSettings
from rhex.control.pronk import PronkController
from rhex.experiments.contract import Experiment, Progress, Result, level_floor_only, register
from rhex.experiments.gait import Hops, StartUp, describe_failure, failure, specific_resistance, toe_stubs
from rhex.experiments.pronk import SETTLE_S
from rhex.experiments.speed_trials import TrialSettings, trial_start
from rhex.experiments.statistics import mean_std
from rhex.params import RobotParams, on_leg_set
from rhex.errors import InputError
from rhex.model.terrain import LENGTH
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BATCH, BodyState, Run, RunLog, fitted_sensors, run_batch
from rhex.simulation.pushes import pushes_of

CONTROLLERS = ("table7", "closed-loop", "both")
BIAS_REST = 1.0       # s: the closed loop's extra standing for its gyro bias (§3.3; averaged over its still second half)
STALL_SPEED = 0.1     # m/s: slower over the last STALL_WINDOW is a stall (chosen: a tenth of the gait's ~1 m/s)
STALL_WINDOW = 5.0    # s (chosen: some 25 hops)
SPEED_TOLERANCE = 0.05                  # of a commanded speed (issue 15's +-5 %)
HEADING_TOLERANCE = math.radians(10.0)  # of a commanded turn (issue 15's +-10 deg)


@dataclass(frozen=True)
class Case:
    """One robustness case: its key (``--cases``), name, parameter overrides, leg set, pushes, model, and the
    commands it needs (None: none)."""

    key: str
    name: str
    overrides: dict = field(default_factory=dict)
    legs: str = "four-bar"
    pushes: tuple[str, ...] = ()
    model: str = "sagittal"
    speed: float | None = None        # m/s, a commanded speed
    yaw_rate: float | None = None     # rad/s, a commanded turn
    turn: float | None = None         # rad, how far to turn

    @property
    def commanded(self) -> bool:
        return self.speed is not None or self.yaw_rate is not None


CASES = (
    Case("linoleum", "linoleum, four-bar legs"), Case("tile", "tile", {"ground.surface": "tile"}),
    Case("carpet", "carpet", {"ground.surface": "carpet"}), Case("radial", "radial legs", legs="radial"),
    Case("push+2", "push +2 N*s", pushes=("2@random:x",)), Case("push-2", "push -2 N*s", pushes=("2@random:-x",)),
    Case("step+2", "step +2 cm", {"ground.terrain": "step:2@3"}),
    Case("step-2", "step -2 cm", {"ground.terrain": "step:-2@3"}),
    Case("slope+5", "slope +5 deg", {"ground.terrain": "slope:5"}),
    Case("slope-5", "slope -5 deg", {"ground.terrain": "slope:-5"}),
    Case("rough1", "rough 1 cm", {"ground.terrain": "rough:1"}),
    Case("speed0.4", "speed 0.4 m/s", speed=0.4), Case("speed0.8", "speed 0.8 m/s", speed=0.8),
    Case("speed1.2", "speed 1.2 m/s", speed=1.2), Case("3d", "3D straight", model="3d"),
    Case("3d-turn", "3D 90 deg turn at 20 deg/s", model="3d", yaw_rate=math.radians(20), turn=math.radians(90)),
)
CASE_KEYS = tuple(case.key for case in CASES)


@dataclass(frozen=True)
class RobustnessSettings(Settings):
    """The controller, and how many runs per case of how long."""

    controller: str = setting("table7", "", "table7: the thesis's open-loop pronk (§4.5-4.6); closed-loop: "
                              "rhex.control.closed_loop; both: the two, one after the other", choices=CONTROLLERS)
    runs: int = setting(25, "", "runs per case (the issue's 25)", low=1, low_open=False, high=1000)
    duration: float = setting(30.0, "s", "each run's length (the issue's 30 s; at most the 60 m course at 1.3 m/s)",
                              low=SETTLE_S + 2 * STALL_WINDOW, low_open=False, high=45.0, metavar="S")
    cases: tuple[str, ...] | None = setting(None, "", "only these cases, comma-separated (none: every case)",
                                            choices=CASE_KEYS, optional=True, sep=",", metavar="KEY,...")
    speed: float | None = setting(None, "m/s", "closed loop: the commanded speed of every case that commands none "
                                  "(default 1 m/s), its runs then judged on it too", optional=True, low=0.0, high=2.0)
    closed_loop: ClosedLoopSettings = setting(doc="the closed loop's gains (rhex.control.closed_loop); the cases and "
                                                  "--speed give its commands", default_factory=ClosedLoopSettings,
                                              cli=False)

    def check(self, name: Namer) -> None:
        closed_loop_only(self, name)
        if self.controller == "table7" and all(case.commanded for case in self.chosen()):
            raise InputError(f"{name.of('cases')} names only cases that command a speed or a turn, which the open "
                             f"loop cannot run; allowed: at least one of "
                             f"{', '.join(c.key for c in CASES if not c.commanded)}, or {name.of('controller')} "
                             "closed-loop or both (a settings file with such cases names its controller too)")

    def chosen(self) -> list[Case]:
        """The cases ``cases`` names (all of them when none), in ``CASES``'s order, each commanding ``speed`` if
        it commands none."""
        return [case if self.speed is None or case.speed is not None else replace(case, speed=self.speed)
                for case in CASES if self.cases is None or case.key in self.cases]

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        level_floor_only(params, "each robustness case sets its own ground")

    def to_dict(self) -> dict:
        return without_commands(super().to_dict())


COMMANDS = ("speed", "yaw_rate", "turn_angle")     # the closed loop's settings that the cases and --speed give


def changed_gains(loop: ClosedLoopSettings) -> dict:
    """The closed loop's settings that differ from its defaults (SI), as a run's JSON records them."""
    default = ClosedLoopSettings().to_dict()
    return {key: value for key, value in loop.to_dict().items() if value != default[key]}


def closed_loop_only(settings: Settings, name: Namer) -> None:
    """Refuse a commanded ``speed`` unless ``controller`` is the closed loop and ``closed_loop`` gains unless it
    runs the closed loop (the open loop takes neither), and ``closed_loop`` commands: the cases and ``speed`` give
    them."""
    if settings.speed is not None and settings.controller != "closed-loop":
        raise InputError(f"{name.of('speed')} commands the closed loop; allowed with {name.of('controller')} "
                         "closed-loop only (the open loop takes no command)")
    loop, default = settings.closed_loop, ClosedLoopSettings()
    given = [f for f in COMMANDS if getattr(loop, f) != getattr(default, f)]
    if given:
        raise InputError(f"closed_loop.{given[0]} is a command: the cases give theirs, and {name.of('speed')} gives "
                         "the speed; allowed in closed_loop: its gains and the start's settings only")
    if loop != default and settings.controller == "table7":
        raise InputError(f"closed_loop settings are the closed loop's; allowed with {name.of('controller')} "
                         "closed-loop or both only (a settings file with them names its controller too)")


def without_commands(data: dict) -> dict:
    """Settings' plain data (:meth:`Settings.to_dict`) with ``closed_loop``'s commands left out: where the cases
    and ``speed`` give them (:func:`closed_loop_only`), the defaults there would misstate what ran."""
    return {**data, "closed_loop": {k: v for k, v in data["closed_loop"].items() if k not in COMMANDS}}


def robustness(params: RobotParams, settings: RobustnessSettings = RobustnessSettings(), *, seed: int = 0,
               progress: Progress | None = None, workers: int = 1) -> Robustness:
    """Every case the controller can run (module docstring), ``settings.runs`` runs each, as batches."""
    plan = [(name, case) for name in controllers_of(settings.controller) for case in settings.chosen()
            if name == "closed-loop" or not case.commanded]
    rows, total = [], len(plan) * settings.runs
    for c, (name, case) in enumerate(plan):
        before = c * settings.runs
        report = None if progress is None else (lambda done, before=before: progress(before + done, total))
        outcomes = case_outcomes(params, case, name, settings.runs, settings.duration, seed, workers=workers,
                                 progress=report, loop=settings.closed_loop)
        rows.append(case_row(case, name, outcomes))
    return Robustness(rows, settings, seed)


def case_outcomes(params: RobotParams, case: Case, controller_name: str, runs: int, duration: float, seed: int, *,
                  make: Callable[[RobotParams, float], PronkController] | None = None, workers: int = 1,
                  progress: Callable[[float], None] | None = None,
                  loop: ClosedLoopSettings = ClosedLoopSettings()) -> list[dict]:
    """``runs`` seeded runs of one case (:func:`outcome` each), as batches of at most ``BATCH``. ``make(params,
    start)``: the controller, instead of the named one with the case's commands (the closed loop's gains
    ``loop``); ``progress(done)``: the runs simulated."""
    closed = controller_name == "closed-loop"
    rest = BIAS_REST if closed else 0.0
    p = on_leg_set(params, case.legs).with_overrides(case.overrides)
    trial, outcomes = TrialSettings(), []
    for first in range(0, runs, BATCH):
        indices = range(first, min(first + BATCH, runs))
        starts = [trial_start(trial, i, seed, case.model) for i in indices]
        controllers = [controller(p, case, start + rest, closed, loop) if make is None else make(p, start + rest)
                       for start, _ in starts]
        batch = [Run(c, duration + rest, initial, course_end, seed=seed * 1000 + i, pushes=pushes_of(case.pushes),
                     **fitted_sensors(c))
                 for c, i, (_, initial) in zip(controllers, indices, starts)]
        report = None if progress is None else (lambda done, first=first, n=len(batch): progress(first + done * n))
        logs = run_batch(p, case.model, batch, workers=workers, progress=report)
        for c, log, (start, _) in zip(controllers, logs, starts):
            outcomes.append(outcome(log, start + rest, p, case))
            if isinstance(c, ClosedLoopPronk):       # its rows now hold the run's end state
                outcomes[-1].update(slippery_floor=bool(c.slippery_floor), grippy_floor=bool(c.grippy_floor))
    return outcomes


def controllers_of(choice: str) -> tuple[str, ...]:
    """The controllers a ``controller`` setting names."""
    return ("table7", "closed-loop") if choice == "both" else (choice,)


def controller(params: RobotParams, case: Case, start: float, closed: bool,
               loop: ClosedLoopSettings = ClosedLoopSettings()) -> PronkController:
    """The case's pronk: Table 7's open loop, or the closed loop of gains ``loop`` with the case's commands (1 m/s
    by default)."""
    if not closed:
        return PronkController(params, start_time=start)
    commands = loop.with_changes({"speed": 1.0 if case.speed is None else case.speed,
                                  "yaw_rate": 0.0 if case.yaw_rate is None else case.yaw_rate, "turn_angle": case.turn})
    return ClosedLoopPronk(params, commands, start_time=start)


def course_end(body: BodyState, t: float) -> bool:
    """The end of the course: a metre short of the terrain's end (:data:`rhex.model.terrain.LENGTH`)."""
    return body.x > LENGTH - 1.0


def outcome(log: RunLog, start: float, params: RobotParams, case: Case | None = None) -> dict:
    """One run's success, its failure (described, "" for none) and hops before it, and its steady gait's speed
    and specific resistance. A run of a commanded case also fails when it misses its command: the steady speed
    off by more than ``SPEED_TOLERANCE``, or the turn, at the end, by more than ``HEADING_TOLERANCE``."""
    stubs = toe_stubs(log)
    startup = StartUp.of(log, start, cap=SETTLE_S, stubs=stubs)
    found = failure(log, stubs_after=startup.end, stubs=stubs)      # falls from the start, stubs after the start-up
    why = describe_failure(found)
    kind, failed_at = ("", log.duration) if found is None else (found[1], found[0])
    k0, window = int(round(startup.end / log.period)), int(round(STALL_WINDOW / log.period))
    if not why and log.n > window and log.travelled(log.n - window, log.n) / STALL_WINDOW < STALL_SPEED:
        why = kind = f"stall: under {STALL_SPEED:g} m/s over the last {STALL_WINDOW:g} s"
    out: dict = {}
    if not log.robot.kind.planar:
        yaw = np.unwrap(log.body_pose()["yaw_rad"])
        out["heading_deg"] = math.degrees(float(yaw[-1] - yaw[0]))
    if not why and log.n > k0 + 1:
        elapsed = (log.n - 1 - k0) * log.period
        speed = log.travelled(k0, log.n) / elapsed
        power = float(log.power[k0:].mean())
        out.update(speed_mps=speed, specific_resistance=specific_resistance(power, speed, params.total_mass,
                                                                               params.sim.gravity))
        if case is not None and case.speed is not None and abs(speed / case.speed - 1.0) > SPEED_TOLERANCE:
            why = kind = f"missed the commanded speed by over {SPEED_TOLERANCE:.0%}"
        if case is not None and case.turn is not None and \
                abs(math.radians(out["heading_deg"]) - case.turn) > HEADING_TOLERANCE:
            why = kind = f"missed the commanded turn by over {math.degrees(HEADING_TOLERANCE):g} deg"
    hops = Hops.of(log, start).stance
    missed = why.startswith("missed")                 # pronked to the end, off its command: no hops to a failure
    out.update({"success": not why, "failure": why, "kind": kind, "hops_to_failure": None if not why or missed else
                sum(1 for a, _ in hops if a * log.period < failed_at)})
    return out


def case_row(case: Case, controller: str, outcomes: list[dict]) -> dict:
    """A case's row: runs, successes, mean speed and specific resistance of the successes, mean hops to failure
    of the runs that fell or stubbed (None where there are none); a commanded case's command and the mean speed
    of all its runs that pronked to the end; a 3D case's mean final heading; the closed loop's runs that sensed a
    slippery floor, their launch's landing unseen, and a grippy one, their launch landing early
    (``slippery_floor_runs``, ``grippy_floor_runs``; none where the law is off: ``slip_trim``, ``grippy_speed`` or
    ``launch_angle`` none)."""
    good = [o for o in outcomes if o["success"]]
    fell = [o["hops_to_failure"] for o in outcomes if not o["success"] and o["hops_to_failure"] is not None]
    mean = (lambda key: mean_std(o[key] for o in good)["mean"] if good else None)
    row = {"name": case.name, "key": case.key, "controller": controller, "runs": len(outcomes), "successes": len(good),
           "speed_mps": mean("speed_mps"), "specific_resistance": mean("specific_resistance"),
           "mean_hops_to_failure": float(np.mean(fell)) if fell else None,
           "failures": sorted({o["kind"] for o in outcomes if not o["success"]})}
    if "slippery_floor" in outcomes[0]:
        row["slippery_floor_runs"] = sum(o["slippery_floor"] for o in outcomes)
        row["grippy_floor_runs"] = sum(o["grippy_floor"] for o in outcomes)
    if case.commanded:
        pronked = [o["speed_mps"] for o in outcomes if "speed_mps" in o]
        row["command"] = {"speed_mps": case.speed, "yaw_rate_deg_s": None if case.yaw_rate is None else
                          math.degrees(case.yaw_rate), "turn_deg": None if case.turn is None else math.degrees(case.turn)}
        row["achieved_speed_mps"] = float(np.mean(pronked)) if pronked else None
    if "heading_deg" in outcomes[0]:
        row["heading_deg"] = mean_std(o["heading_deg"] for o in outcomes)
    return row


@dataclass
class Robustness(Result):
    """The cases' rows (:func:`case_row`); files: the table, the JSON and the success-rate figure."""

    cases: list[dict]
    settings: RobustnessSettings
    seed: int

    stem = "robustness"
    columns = ("name", "controller", "runs", "successes", "speed_mps", "specific_resistance", "mean_hops_to_failure")

    @property
    def title(self) -> str:
        s = self.settings
        which = "table7 and closed-loop pronks" if s.controller == "both" else f"{s.controller} pronk"
        at = "" if s.speed is None else f" at {s.speed:g} m/s"
        return f"Robustness of the {which}{at}: {s.runs} runs of {s.duration:g} s per case"

    def to_json(self) -> dict:
        s = self.settings
        skipped = [case.name for case in s.chosen() if case.commanded] if s.controller != "closed-loop" else []
        return {"cases": self.cases, "skipped_cases": skipped,
                "settings": {"controller": s.controller, "runs": s.runs, "duration_s": s.duration, "seed": self.seed,
                             "cases": None if s.cases is None else list(s.cases), "speed_mps": s.speed,
                             "closed_loop": changed_gains(s.closed_loop)}}

    def rows(self) -> list[dict]:
        return self.cases

    def figures(self, out: Path | None) -> list[Path]:
        if out is None:
            return []
        from rhex.plotting.robustness import success_rates

        path = out / "robustness.png"
        success_rates(self.cases, path)
        return [path]


EXPERIMENT = register(Experiment(
    name="robustness",
    description="The pronk on a fixed list of cases (module rhex.experiments.robustness): floors (linoleum, tile, "
                "carpet), leg sets (four-bar, radial), +-2 N*s pushes at a random phase, +-2 cm steps, +-5 deg "
                "slopes, 1 cm rough ground, the 3D model; per case the successes of --runs runs of --duration s "
                "(no fall, no toe stub of the steady gait, no stall), speed, specific resistance and the hops "
                "to failure. The closed loop (--controller closed-loop) also runs the speed commands 0.4, 0.8 "
                "and 1.2 m/s and a 90 deg turn at 20 deg/s in 3D; for the open-loop gait they are listed as "
                "skipped.",
    settings=RobustnessSettings, run=robustness, legs=None, out="runs/robustness", progress="run", batched=True))
