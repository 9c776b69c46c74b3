"""The speed trials (§4.6, Table 6): pronk across two lines 2 m apart and time it.

Each run starts standing; the pronking controller starts after a short,
seeded delay, the robot runs up ``run_up`` metres (2 m, time to settle into
the gait) to the first line and is timed to the second, 2 m further (the
thesis timed the lines with a button on the remote). Runs differ by small
seeded variations of the initial state: body pitch (+-1 deg), each leg's
standing angle (+-1 deg), the start delay (0.2 +- 0.05 s), and the
sensor-noise seed. A run succeeds if it reaches the second line within the
timeout (else it stalled), with no flip or body strike before it and no toe
stub between the lines (the timed trial); a stub during the run-up is
reported as ``startup_failure``. A failed run's ``failure`` says what and
when; its kind (what, without the time: :attr:`TimedRun.failure_kind`) is
kept as data, for :mod:`rhex.experiments.surfaces` to group runs by.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from rhex.control.closed_loop import ClosedLoopPronk, ClosedLoopSettings
from rhex.control.interface import Controller
from rhex.control.pronk import GaitParams, PronkController, PronkGait, ServoGains
from rhex.control.touchdown import TouchdownSettings
from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.gait import (FLIP_WHY, STRIKE_WHY, STUB_WHY, Hops, crossing_time, describe_failure, failure,
                                   specific_resistance, toe_stubs)
from rhex.experiments.statistics import mean_std
from rhex.model import MODEL_KINDS, slip
from rhex.model.kinds import model_kind
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BATCH, BodyState, InitialState, Run, RunLog, fitted_sensors, run_batch
from rhex.tables import format_table

CONTROLLERS = ("table7", "closed-loop")
TABLE6 = {"speed_mps": 0.97, "power_w": 140.0, "specific_resistance": 1.85, "runs": 25, "successes": 20}  # §4.6


@dataclass(frozen=True)
class TrialSettings(Settings):
    """The timed runs (§4.6): how many, how long each may take, the course, the seeded variations of the start."""

    runs: int = setting(25, "", "number of runs (Table 6: 25)", low=1, low_open=False, high=1000)
    timeout: float = setting(20.0, "s", "give up on a run this long after release", low=2.0, low_open=False,
                             high=600.0, metavar="S")
    run_up: float = setting(2.0, "m", "run-up to the first line (chosen: time to settle into the gait)", cli=False)
    distance: float = setting(2.0, "m", "from the first line to the second (§4.6)", cli=False)
    pitch_spread: float = setting(math.radians(1.0), "rad", "uniform +- spread of the initial body pitch (chosen)",
                                  edge="deg", low=0.0, low_open=False, high=math.radians(10), cli=False)
    leg_spread: float = setting(math.radians(1.0), "rad", "uniform +- spread of each model leg's standing angle "
                                "(chosen)", edge="deg", low=0.0, low_open=False, high=math.radians(10), cli=False)
    start_delay: float = setting(0.2, "s", "the gait starts this long after release (chosen)", low=0.0,
                                 low_open=False, cli=False)
    start_spread: float = setting(0.05, "s", "uniform +- spread of the start delay (chosen)", low=0.0,
                                  low_open=False, cli=False)

    def check(self, name: Namer) -> None:
        if self.start_spread > self.start_delay:
            raise InputError(f"{name.of('start_spread')} = {name.show('start_spread', self.start_spread)} is out "
                             f"of range; allowed: 0 to {name.of('start_delay')} (the gait cannot start before release)")
        if self.start_delay + self.start_spread >= self.timeout:
            raise InputError(f"{name.of('timeout')} = {name.show('timeout', self.timeout)} is too short: the gait "
                             f"may start as late as {self.start_delay + self.start_spread:g} s")


@dataclass(frozen=True)
class SpeedTrialSettings(TrialSettings):
    """The speed trials: the timed runs, the model, and the pronking controller's settings (§4.5-4.6)."""

    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    gait: PronkGait = setting(doc="override a Table 7 gait value (SI inside; degrees and deg/s here), e.g. "
                                  "--gait front.touchdown_angle=20", default_factory=PronkGait,
                              metavar="GROUP.NAME=VALUE")
    gains: ServoGains = setting(doc="the servo gains per phase (§4.5)", default_factory=ServoGains, cli=False)
    touchdown: TouchdownSettings = setting(doc="the current-based touchdown detector (§4.5, Fig. 36)",
                                           default_factory=TouchdownSettings, cli=False)
    controller: str = setting("table7", "", "table7: the thesis's open-loop pronk (§4.5-4.6); closed-loop: "
                              "rhex.control.closed_loop (with the VG941-3D gyro fitted)", choices=CONTROLLERS)
    closed_loop: ClosedLoopSettings = setting(doc="the closed loop's commands and gains (rhex.control.closed_loop)",
                                              default_factory=ClosedLoopSettings, cli=False)

    def make_controller(self, params: RobotParams, start: float) -> PronkController:
        """The pronking controller, its gait starting at ``start`` (s)."""
        if self.controller == "closed-loop":
            return ClosedLoopPronk(params, self.closed_loop, front=self.gait.front, back=self.gait.back,
                                   gains=self.gains, touchdown=self.touchdown, start_time=start)
        return PronkController(params, self.gait.front, self.gait.back, gains=self.gains, touchdown=self.touchdown,
                               start_time=start)


DIVERGED = "simulation diverged"   # the failure kind of a run whose simulation diverged


def line_crossing(time: np.ndarray, x: np.ndarray, line: float) -> float | None:
    """First time the body centre crosses ``x = line`` (s, interpolated), or None."""
    past = np.flatnonzero(x >= line)
    return None if past.size == 0 else crossing_time(time, x, int(past[0]), line)


@dataclass
class TimedRun:
    """One run across the lines: its Table 6 row, log and controller, and the log rows between the lines
    (None if the robot did not reach both)."""

    row: dict
    log: RunLog
    controller: Controller
    window: tuple[int, int] | None
    failure_kind: str      # the row's failure without its time (FLIP_WHY, STRIKE_WHY, STUB_WHY, DIVERGED or the
                           # stall), "" for a success


def trial_start(settings: TrialSettings, index: int, seed: int, kind: str) -> tuple[float, InitialState]:
    """Run ``index``'s seeded start (module docstring): when its gait starts (s), and its initial state."""
    rng = np.random.default_rng([seed, index])
    start = settings.start_delay + rng.uniform(-1, 1) * settings.start_spread
    initial = InitialState(hip_angles=tuple(rng.uniform(-1, 1, model_kind(kind).n_legs) * settings.leg_spread),
                           pitch=float(rng.uniform(-1, 1) * settings.pitch_spread))
    return start, initial


def timed_runs(params: RobotParams, indices: Sequence[int], settings: TrialSettings,
               make_controller: Callable[[RobotParams, float], Controller], *, seed: int = 0,
               kind: str = "sagittal", workers: int = 1,
               progress: Callable[[float], None] | None = None) -> list[TimedRun]:
    """Runs ``indices`` of the trials seeded by ``seed``, of the controller ``make_controller(params, start_time)``
    (module docstring) with the sensors it reads (:func:`rhex.simulation.fitted_sensors`), simulated as one batch
    on ``workers`` threads; ``progress(done)``: the fraction simulated (:func:`rhex.simulation.run_batch`)."""
    runs, starts = [], []
    finish = settings.run_up + settings.distance

    def past_finish(body: BodyState, t: float) -> bool:
        return body.x > finish + 0.05

    for index in indices:
        start, initial = trial_start(settings, index, seed, kind)
        controller = make_controller(params, start)
        runs.append(Run(controller, settings.timeout, initial, past_finish, seed=seed * 1000 + index,
                        **fitted_sensors(controller)))
        starts.append(start)
    logs = run_batch(params, kind, runs, workers=workers, progress=progress)
    return [_timed(params, index, settings, start, log, run.controller)
            for index, start, log, run in zip(indices, starts, logs, runs)]


def _timed(params: RobotParams, index: int, settings: TrialSettings, start: float, log: RunLog,
           controller: Controller) -> TimedRun:
    """A run's Table 6 row from its log."""
    finish = settings.run_up + settings.distance
    x = log.body_pose()["x_m"]
    t1 = line_crossing(log.time, x, settings.run_up)
    t2 = line_crossing(log.time, x, finish)
    stubs = toe_stubs(log)
    found = failure(log, stubs=stubs)
    startup = ""
    if found is not None and found[1] == STUB_WHY and (t1 is None or found[0] < t1):
        # a stub in the run-up is reported apart; flips and strikes count from the start, stubs from line 1
        startup = describe_failure(found)
        found = failure(log, stubs_after=t1 if t1 is not None else log.duration, stubs=stubs)
    if found is not None and t2 is not None and found[0] > t2:
        found = None                           # after the finish line: not part of the trial
    why = describe_failure(found)
    what = "" if found is None else found[1] if found[1] in (FLIP_WHY, STRIKE_WHY, STUB_WHY) else DIVERGED
    if not why and t2 is None:
        why = what = f"stall: did not reach the second line within {settings.timeout:g} s"
    row = {"run": index + 1, "success": not why, "failure": why, "startup_failure": startup, "start_s": start}
    window = None
    if t1 is not None and t2 is not None:
        k1, k2 = int(t1 / log.period), int(math.ceil(t2 / log.period))
        window = (k1, k2)
        elapsed = t2 - t1
        power = float(log.power[k1:k2].mean())
        speed = settings.distance / elapsed
        hops = Hops.of(log, t1)
        stance = [(a, b) for a, b in hops.stance if b <= k2]
        flight = [(a, b) for a, b in hops.flight if b <= k2]
        z = log.body_pose()["z_m"]
        apex = [float(z[a:b].max() - z[a]) for a, b in flight]
        lowest_toe = log.toe_clearance().min(axis=1)
        clearance = [float(lowest_toe[a:b].max()) for a, b in flight]
        row.update({
            "elapsed_s": elapsed, "speed_mps": speed, "power_w": power, "distance_m": settings.distance,
            "specific_resistance": specific_resistance(power, speed, params.total_mass, params.sim.gravity),
            "stance_time_ms": float(np.mean([(b - a) * log.period for a, b in stance]) * 1e3) if stance else float("nan"),
            "flight_time_ms": float(np.mean([(b - a) * log.period for a, b in flight]) * 1e3) if flight else float("nan"),
            "apex_height_m": float(np.mean(apex)) if apex else float("nan"),
            "ground_clearance_m": float(np.mean(clearance)) if clearance else float("nan"),
            "rms_current_a": float(np.sqrt((log.motor_current[k1:k2] ** 2).mean(axis=0)).max()),
        })
    return TimedRun(row, log, controller, window, what)


def speed_trials(params: RobotParams, settings: SpeedTrialSettings = SpeedTrialSettings(), *, seed: int = 0,
                 progress: Progress | None = None, workers: int = 1) -> SpeedTrials:
    """All runs of the pronking controller (in batches of ``BATCH`` robots on ``workers`` threads), the
    statistics over the successful ones, and the SLIP model's predictions beside them."""
    rows, kinds = [], []
    for first in range(0, settings.runs, BATCH):
        batch = range(first, min(first + BATCH, settings.runs))
        report = None if progress is None else (lambda done, first=first, n=len(batch):
                                                progress(first + done * n, settings.runs))
        for run in timed_runs(params, batch, settings, settings.make_controller, seed=seed, kind=settings.model,
                              workers=workers, progress=report):
            rows.append(run.row)
            kinds.append(run.failure_kind)
    statistics = trial_statistics(rows)
    return SpeedTrials(rows, kinds, statistics, slip_comparison(params, statistics, settings.gait.front), settings,
                       seed)


def reached_second_line(rows: list[dict]) -> list[dict]:
    """The runs timed between the lines, successful or not (stubs or a fall after the first line)."""
    return [r for r in rows if "elapsed_s" in r]


def trial_statistics(rows: list[dict]) -> dict:
    """Table 6's statistics over the successful runs, and speed, power and ε over every run that reached the
    second line."""
    good = [r for r in rows if r["success"]]
    timed = reached_second_line(rows)

    def stats(key: str, among: list[dict] | None = None) -> dict:
        return mean_std(r[key] for r in (good if among is None else among) if key in r)

    return {"runs": len(rows), "successes": len(good), "speed_mps": stats("speed_mps"), "power_w": stats("power_w"),
            "specific_resistance": stats("specific_resistance"), "stance_time_ms": stats("stance_time_ms"),
            "flight_time_ms": stats("flight_time_ms"), "apex_height_m": stats("apex_height_m"),
            "ground_clearance_m": stats("ground_clearance_m"),
            "all_timed_runs": {"runs": len(timed), "speed_mps": stats("speed_mps", timed),
                               "power_w": stats("power_w", timed),
                               "specific_resistance": stats("specific_resistance", timed)}}


@dataclass
class SpeedTrials(Result):
    """The runs' Table 6 rows (``trials``) and their failures' kinds, the statistics (:func:`trial_statistics`)
    and the SLIP model beside them (:func:`slip_comparison`)."""

    trials: list[dict]
    failure_kinds: list[str]       # per run: TimedRun.failure_kind
    statistics: dict
    slip_model: dict
    settings: SpeedTrialSettings
    seed: int

    stem = "speed_trials"
    columns = ("run", "success", "elapsed_s", "speed_mps", "power_w", "distance_m", "specific_resistance",
               "stance_time_ms", "flight_time_ms", "failure", "startup_failure")

    @property
    def title(self) -> str:
        return f"Speed trials (Table 6): {self.settings.distance:g} m between the lines"

    def to_json(self) -> dict:
        s = self.settings
        return {**self.statistics, "slip_model": self.slip_model, "thesis_table6": TABLE6, "trials": self.trials,
                "settings": {"runs": s.runs, "run_up_m": s.run_up, "distance_m": s.distance, "timeout_s": s.timeout,
                             "pitch_spread_deg": math.degrees(s.pitch_spread),
                             "leg_spread_deg": math.degrees(s.leg_spread), "start_delay_s": s.start_delay,
                             "start_spread_s": s.start_spread, "seed": self.seed, "model": s.model}}

    def rows(self) -> list[dict]:
        return self.trials

    def status(self) -> tuple[int, str | None]:
        diverged = self.failure_kinds.count(DIVERGED)
        if diverged:
            return 1, f"{diverged} of {len(self.trials)} runs' simulations diverged (their rows say when and why)"
        return 0, None

    def report(self) -> str:
        r, t = self.statistics, TABLE6
        s, pw, e, a = r["speed_mps"], r["power_w"], r["specific_resistance"], r["all_timed_runs"]
        slip_rows = [{"quantity": k, "model": v.get("model"), "measured": v.get("measured", v.get("commanded_front"))}
                     for k, v in self.slip_model.items()]
        return "\n".join([
            super().report(),
            f"{r['successes']} of {r['runs']} runs succeeded; speed {s['mean']:.3f} +- {s['std']:.3f} m/s, "
            f"power {pw['mean']:.1f} +- {pw['std']:.1f} W, specific resistance {e['mean']:.2f} +- {e['std']:.2f} "
            f"(Table 6: {t['successes']} of {t['runs']}, {t['speed_mps']:g} m/s, {t['power_w']:g} W, "
            f"{t['specific_resistance']:g})",
            f"over all {a['runs']} runs that reached the second line: speed {a['speed_mps']['mean']:.3f} m/s, "
            f"power {a['power_w']['mean']:.1f} W, specific resistance {a['specific_resistance']['mean']:.2f}",
            format_table(slip_rows, ["quantity", "model", "measured"],
                         title="SLIP model (Eq. 20-23) beside the measurements")])


def slip_comparison(params: RobotParams, statistics: dict, front: GaitParams) -> dict:
    """The SLIP model's stance time (Eq. 20), flight time (Eq. 23, from the measured apex), touchdown
    angle for the measured speed (Eq. 21) and top speed at 25 deg (Eq. 22), beside the measurements
    (``statistics``: :func:`trial_statistics`)."""
    stance = slip.stance_time(params.total_mass, params.total_stiffness)
    speed, apex = statistics["speed_mps"]["mean"], statistics["apex_height_m"]["mean"]
    out = {"stance_time_ms": {"model": stance * 1e3, "measured": statistics["stance_time_ms"]["mean"]},
           "top_speed_mps": {"model": slip.top_speed(math.radians(25), stance, params.leg.length), "measured": speed}}
    if math.isfinite(apex) and apex >= 0:
        out["flight_time_ms"] = {"model": slip.flight_time(apex, params.sim.gravity) * 1e3,
                                 "measured": statistics["flight_time_ms"]["mean"]}
    if math.isfinite(speed):
        try:
            angle = math.degrees(slip.touchdown_angle(speed, stance, params.leg.length))
        except ValueError:
            angle = float("nan")
        out["touchdown_angle_deg"] = {"model": angle, "commanded_front": math.degrees(front.touchdown_angle)}
    return out


EXPERIMENT = register(Experiment(
    name="speed-trials",
    description="Pronking runs across two lines 2 m apart (§4.6, Table 6), with small seeded variations of the "
                "initial state; per run: elapsed time, mean speed, mean electrical power, specific resistance; "
                "statistics over the successful runs and the SLIP model's predictions beside them.",
    settings=SpeedTrialSettings, run=speed_trials, legs="four-bar", out="runs/speed-trials", progress="run",
    batched=True))
