"""The tripod walk (§1.3, Fig. 3) in the 3D model, and the walking-speed study of §1.4.

A walk starts standing, lifts one tripod, walks the Buehler clock of
:mod:`rhex.control.tripod` and measures, after a settling time and over a
whole number of clock cycles: forward speed, mean electrical power (what the
battery delivers), specific resistance ε = P/(m g v) (§4.8), roll and pitch,
and from true contact (analysis only; the controller never sees it) each
leg's duty factor, touchdown phase and which legs are down together.

*Statically stable* (§1.3: "if the robot were frozen in motion at any point,
it would not fall over") is tested with the support-polygon criterion: at
every logged instant of the window at least three legs support the robot and
the ground projection of the whole robot's centre of mass lies strictly
inside the convex hull of their toes. A leg supports when its spring carries
load (compressed at least ``SUPPORT_COMPRESSION``, 1 mm = 1.9 N) and its toe
is within ``SUPPORT_CLEARANCE`` (1 mm) of the floor: the toe is a 20 g
unsprung mass on a stiff contact, and under a loaded spring it hops up to
~0.9 mm off the floor for a few milliseconds (measured walking RHexLib's
period, duty and sweep; the spring stays compressed ~3 mm meanwhile), which a
frozen robot would settle onto;
a leg whose spring is relaxed carries nothing, even if its toe grazes the
floor. The *margin* is the COM's distance to the nearest hull edge
(negative outside, -inf with fewer than three legs supporting).

§1.4's prediction: in a statically stable walk the recirculating tripod turns
~300 deg in the ~200 ms its partner sweeps the last 60 deg of stance, at the
5 rev/s no-load leg speed, which gives ~0.7 m/s with 14 cm legs.
:func:`recirculation_limit` is that argument for any sweep, duty factor and
hip speed.

Two experiments: ``rhex walk`` (:func:`walk`: :class:`WalkSettings` in, a :class:`WalkRun` out) and
``rhex walk-sweep`` (:func:`walk_sweep`: :class:`WalkSweepSettings` in, a :class:`WalkSweep` out).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from rhex.control.tripod import STATES, TRIPOD_A, TripodGait, TripodWalk, WalkGains
from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, SimulationRun, register
from rhex.experiments.gait import describe_failure, failure, specific_resistance, value_range
from rhex.series import merge_gaps
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BATCH, Run, RunLog, run_batch
from rhex.simulation.log_file import format_setting, log_every_setting
from rhex.simulation.pushes import push_setting, pushes_of
from rhex.tables import format_table

THESIS_SPEED_MPS = 0.7            # §1.4: "maximum walking speed of approximately 0.7 m/s"
THESIS_RECIRCULATION_S = 0.2      # §1.4: "~300 degree arc (approximately 200 ms ...)"
THESIS_LEG_SPEED = 5 * 2 * math.pi   # rad/s, §1.4: "no-load maximum leg speed of 5 rev/s"
SUPPORT_CLEARANCE = 1e-3          # m, toe height up to which a loaded leg still supports (see above)
SUPPORT_COMPRESSION = 1e-3        # m, spring compression of a leg that carries load (1.9 N at 1879 N/m, Table 9)
START_S = 0.2                     # s standing before the walk starts (chosen)
SETTLE_S = 1.0                    # s after the clock starts before measuring (chosen: the first steps from standing)
MAX_DURATION_S = 3600.0           # s, the longest walk
MAX_GRID = 400                    # walks in one sweep (chosen: a bound on a sweep's run time)
FIG3_CYCLES = 2                   # clock periods on Fig. 3 redrawn (chosen: each tripod's stance and flight twice)


def walk_time(period: float, settle: float) -> float:
    """How long a walk needs after its start (s): half a cycle to lift a tripod, ``settle``, one whole cycle."""
    return period / 2 + settle + period


@dataclass(frozen=True)
class WalkSettings(TripodGait):
    """One walk: its gait (the clock's period, duty, sweep and offset, RHexLib's walk unless given: the fields
    of :class:`TripodGait`), when it starts and stops, how long it runs, when it is measured, and the gains."""

    duration: float = setting(10.0, "s", "simulated time", high=MAX_DURATION_S)
    start: float = setting(START_S, "s", "start walking at this time", low=0.0, low_open=False)
    stop: float | None = setting(None, "s", "stop at the next half cycle after this time and stand", optional=True)
    settle: float = setting(SETTLE_S, "s", "measure from this long after the clock starts", low=0.0, low_open=False,
                            cli=False)
    gains: WalkGains = setting(doc="the hips' PD gains (chosen)", default_factory=WalkGains, cli=False)
    format: str = format_setting()
    log_every: int = log_every_setting()
    push: tuple[str, ...] = push_setting()

    @property
    def gait(self) -> TripodGait:
        return TripodGait(self.period, self.duty, self.sweep, self.offset)

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        """The hips can turn the gait at their rated speed (Table 9)."""
        self.check_speed(params.motor.max_hip_speed, name)

    def check(self, name: Namer) -> None:
        """The gait's rule, the pushes, and a run that reaches at least one whole clock cycle after the settling
        time."""
        super().check(name)
        pushes_of(self.push, name.of("push"), duration=self.duration, planar=False)
        if self.start >= self.duration:
            raise InputError(f"{name.of('start')} = {name.show('start', self.start)} is out of range; allowed: 0 to "
                             f"below {name.of('duration')}")
        if self.stop is not None and not self.start < self.stop <= self.duration:
            raise InputError(f"{name.of('stop')} = {name.show('stop', self.stop)} is out of range; allowed: after "
                             f"{name.of('start')} = {name.show('start', self.start)}, up to {name.of('duration')}")
        end, what = (self.duration, "duration") if self.stop is None else (self.stop, "stop")
        needed = self.start + walk_time(self.period, self.settle)
        if end < needed:
            raise InputError(f"{name.of(what)} = {name.show(what, end)} is too short: the gait needs at least "
                             f"{needed:.4g} s ({name.of('start')}, then half a cycle to lift a tripod, "
                             f"{self.settle:g} s settling and one whole cycle to measure)")


def walk(params: RobotParams, settings: WalkSettings = WalkSettings(), *, seed: int = 0,
         progress: Progress | None = None) -> WalkRun:
    """One tripod walk in the 3D model (module docstring): its log and summary."""
    (log, summary), = walks(params, [settings], seed=seed,
                            progress=None if progress is None else lambda done: progress(done * settings.duration,
                                                                                         settings.duration))
    return WalkRun(log, summary, settings, params, seed)


def walks(params: RobotParams, settings: Sequence[WalkSettings], *, seed: int = 0, workers: int = 1,
          progress: Callable[[float], None] | None = None) -> list[tuple[RunLog, dict]]:
    """Tripod walks in the 3D model, one per settings, simulated as one batch: each one's log and summary;
    ``progress(done)``: the fraction simulated (:func:`rhex.simulation.run_batch`)."""
    runs = [Run(TripodWalk(params, s.gait, gains=s.gains, start_time=s.start, stop_time=s.stop), s.duration,
                seed=seed, pushes=pushes_of(s.push)) for s in settings]
    logs = run_batch(params, "3d", runs, workers=workers, progress=progress)
    return [(log, walk_summary(log, run.controller, s)) for log, run, s in zip(logs, runs, settings)]


@dataclass
class WalkRun(SimulationRun):
    """A walk: its log and the summary of :func:`walk_summary` (the JSON); files: the log
    (``timeseries.parquet`` or ``timeseries.csv``), ``run.json`` (what ran, the log file and the summary) and
    five figures of the legs and the body."""

    settings: WalkSettings
    experiment = "walk"

    def figures(self, out: Path | None) -> list[Path]:
        from rhex.plotting import gait as figures
        from rhex.plotting.walking import tripod_clock

        paths = [out / name for name in ("leg_angles.png", "leg1_trajectory.png", "body_motion.png",
                                         "horizontal_motion.png", "electrical.png")]
        tripod_clock(self.log, paths[0], gait=self.settings.gait, walking_state=STATES.index("walk"),
                     settle=self.settings.settle, cycles=FIG3_CYCLES)
        figures.leg_trajectory(self.log, paths[1], leg=1, state_names=STATES)
        figures.body_motion(self.log, paths[2])
        figures.horizontal_motion(self.log, paths[3])
        figures.electrical(self.log, paths[4])
        return paths

    def rows(self) -> list[dict]:
        s = self.summary
        rows = [{"quantity": "mean speed", "value": s.get("speed_mps"), "unit": "m/s"},
                {"quantity": "rigid-leg rolling speed", "value": s["kinematic_speed_mps"], "unit": "m/s"},
                {"quantity": "mean electrical power", "value": s.get("power_w"), "unit": "W"},
                {"quantity": "specific resistance", "value": s.get("specific_resistance"), "unit": "1"}]
        if "roll_deg" in s:
            duty = s["duty_factor"]
            groups = ", ".join(f"{'-'.join(map(str, g['legs'])) or 'none'} {100 * g['fraction']:.0f}%"
                               for g in s["stance_groups"][:4])
            rows += [{"quantity": "roll min / max", "value": f"{s['roll_deg']['min']:.1f} / {s['roll_deg']['max']:.1f}",
                      "unit": "deg"},
                     {"quantity": "pitch min / max",
                      "value": f"{s['pitch_deg']['min']:.1f} / {s['pitch_deg']['max']:.1f}", "unit": "deg"},
                     {"quantity": "duty factor commanded", "value": duty["commanded"], "unit": ""},
                     {"quantity": "duty factor legs 1-6", "value": " ".join(f"{d:.3f}" for d in duty["measured"]),
                      "unit": ""},
                     {"quantity": "legs down together", "value": groups, "unit": "% of time"},
                     {"quantity": "statically stable", "value": s["statically_stable"], "unit": ""},
                     {"quantity": "min support margin", "value": s["min_support_margin_m"] * 100, "unit": "cm"}]
        rows.append({"quantity": "failure", "value": s["failure"] or "none", "unit": ""})
        return rows

    def report(self) -> str:
        s = self.summary
        title = (f"rhex walk: 3d model, {s.get('window_s', 0.0):.2f} s ({s.get('cycles', 0)} cycles) after "
                 f"{self.settings.settle:g} s of walking")
        return "\n".join([format_table(self.rows(), ["quantity", "value", "unit"], title=title),
                          f"wrote {self.log_file}, run.json and 5 figures"])

    def status(self) -> tuple[int, str | None]:
        if not self.log.complete:
            return 1, f"{self.log.failure}; the partial log in {self.folder} is marked incomplete"
        return 0, None


def measurement_window(log: RunLog, controller: TripodWalk, settings: WalkSettings) -> tuple[int, int] | None:
    """Log rows [k0, k1) of the whole clock cycles from ``settle`` after walking started to the stop or the end."""
    if controller.walk_start is None:
        return None
    period = controller.gait.period
    begin = controller.walk_start + settings.settle
    end = min(log.duration, settings.stop if settings.stop is not None else log.duration)
    cycles = math.floor((end - begin) / period + 1e-9)
    if cycles < 1:
        return None
    k0 = int(round(begin / log.period))
    return k0, k0 + int(round(cycles * period / log.period))


def walk_summary(log: RunLog, controller: TripodWalk, settings: WalkSettings) -> dict:
    """Speed, power, ε, attitude, duty factors, stance groups and static stability of a walk."""
    gait = controller.gait
    p = log.robot.params
    out = {"gait": gait_record(gait), "complete": log.complete, "failure": describe_failure(failure(log)),
           "kinematic_speed_mps": kinematic_speed(gait, p.leg.length),
           "recirculation_limit_mps": recirculation_limit(gait.sweep, gait.duty, p.leg.length, p.motor.max_hip_speed)}
    window = measurement_window(log, controller, settings)
    if window is None:
        out.update({"window_s": 0.0, "cycles": 0})
        return out
    k0, k1 = window
    pose = log.body_pose()
    duration = (k1 - k0) * log.period
    speed = float((pose["x_m"][k1 - 1] - pose["x_m"][k0]) / ((k1 - 1 - k0) * log.period))
    power = float(log.power[k0:k1].mean())
    contact = log.contact()[k0:k1]
    margin = support_margin(log)[k0:k1]
    phases = touchdown_phases(log, controller, k0, k1)
    out.update({
        "window_s": duration,
        "cycles": int(round(duration / gait.period)),
        "speed_mps": speed,
        "lateral_drift_m": float(pose["y_m"][k1 - 1] - pose["y_m"][k0]),
        "yaw_drift_deg": float(np.degrees(np.diff(np.unwrap(pose["yaw_rad"][[k0, k1 - 1]]))[0])),
        "power_w": power,
        "specific_resistance": specific_resistance(power, speed, p.total_mass, p.sim.gravity),
        "roll_deg": value_range(np.degrees(pose["roll_rad"][k0:k1])),
        "pitch_deg": value_range(np.degrees(pose["pitch_rad"][k0:k1])),
        "duty_factor": {"commanded": gait.duty, "measured": contact.mean(axis=0).tolist()},
        "touchdown_phase": {"commanded": [float(x) for x in commanded_touchdown_phase(gait)],
                            "measured": phases},
        "stance_groups": stance_groups(contact),
        "min_legs_down": int(contact.sum(axis=1).min()),
        "min_legs_supporting": int(supporting(log)[k0:k1].sum(axis=1).min()),
        "tripod_down_fraction": float(tripod_down(contact).mean()),
        "statically_stable": bool(np.all(margin > 0.0)) and not out["failure"],
        "stable_fraction": float(np.mean(margin > 0.0)),
        "min_support_margin_m": float(margin.min()),
    })
    return out


def gait_record(gait: TripodGait) -> dict:
    """The gait as recorded in summaries (degrees: an output edge)."""
    return {"period_s": gait.period, "duty": gait.duty, "sweep_deg": math.degrees(gait.sweep),
            "offset_deg": math.degrees(gait.offset), "stance_speed_radps": gait.stance_speed,
            "recirculation_speed_radps": gait.recirculation_speed}


def kinematic_speed(gait: TripodGait, leg_length: float) -> float:
    """Forward speed of rigid legs rolling without slip: the toe's horizontal travel over the sweep
    ``L (sin(offset + sweep/2) - sin(offset - sweep/2))`` per stance time ``duty * period``, m/s."""
    chord = leg_length * (math.sin(gait.offset + gait.sweep / 2) - math.sin(gait.offset - gait.sweep / 2))
    return chord / (gait.duty * gait.period)


def recirculation_limit(sweep: float, duty: float, leg_length: float, hip_speed: float) -> float:
    """§1.4's speed limit, m/s: the recirculation ``2*pi - sweep`` at ``hip_speed`` sets the shortest cycle,
    ``period = (2*pi - sweep) / ((1 - duty) * hip_speed)``, and the stance chord ``2 L sin(sweep/2)`` is
    covered in ``duty * period``. At duty 0.5, 60 deg and 5 rev/s this is 0.84 m/s; §1.4 rounds the
    167 ms recirculation to ~200 ms and gets ~0.7 m/s."""
    period = (2 * math.pi - sweep) / ((1.0 - duty) * hip_speed)
    return 2 * leg_length * math.sin(sweep / 2) / (duty * period)


def no_load_hip_speed(params: RobotParams) -> float:
    """Eq. 9's no-load hip speed at d = 1 on the open-circuit battery, ``V0 * K_s / N`` (48 rad/s), rad/s."""
    return params.battery.open_circuit_voltage * params.motor.speed_constant / params.motor.gear_ratio


def commanded_touchdown_phase(gait: TripodGait) -> np.ndarray:
    """Each leg's commanded touchdown on the clock of tripod 1-3-5 (cycles in [0, 1))."""
    return np.where(TRIPOD_A, (1.0 - gait.duty) / 2, (2.0 - gait.duty) / 2 % 1.0)


def touchdown_phases(log: RunLog, controller: TripodWalk, k0: int, k1: int) -> list[float | None]:
    """Circular mean of each leg's touchdown times on the clock of tripod 1-3-5 (cycles in [0, 1)).

    A touchdown is the start of a contact after at least a quarter of the commanded recirculation time
    in the air: shorter gaps are the toe chattering on the floor (a few ms), while a real recirculation
    lasts ``(1 - duty) * period``, 200 ms for RHexLib's gait."""
    gait = controller.gait
    min_gap = max(1, int(0.25 * (1.0 - gait.duty) * gait.period / log.period))
    contact = log.contact()
    out: list[float | None] = []
    for j in range(log.robot.n_legs):
        starts = [a for a, _ in merge_gaps(contact[:, j], min_gap) if k0 < a < k1]
        if not starts:
            out.append(None)
            continue
        phase = (np.array(starts) * log.period - controller.walk_start) / gait.period
        mean = np.angle(np.mean(np.exp(2j * np.pi * phase))) / (2 * np.pi)
        out.append(float(mean % 1.0))
    return out


def stance_groups(contact: np.ndarray, top: int = 6) -> list[dict]:
    """The sets of legs (1-6) down together, with the fraction of the time each set is, most frequent first."""
    codes = contact.astype(np.int64) @ (1 << np.arange(contact.shape[1]))
    values, counts = np.unique(codes, return_counts=True)
    order = np.argsort(-counts, kind="stable")[:top]
    return [{"legs": [j + 1 for j in range(contact.shape[1]) if values[i] >> j & 1],
             "fraction": float(counts[i] / codes.size)} for i in order]


def tripod_down(contact: np.ndarray) -> np.ndarray:
    """(n,) bool: all three legs of at least one tripod touch the floor (the simpler tripod criterion)."""
    return contact[:, TRIPOD_A].all(axis=1) | contact[:, ~TRIPOD_A].all(axis=1)


def centre_of_mass(log: RunLog) -> np.ndarray:
    """(n, 3) world position of the whole robot's centre of mass, m."""
    rob = log.robot
    m = rob.model
    data = mujoco.MjData(m)
    mass = m.body_mass.copy()
    mass[0] = 0.0   # the world body
    out = np.empty((log.n, 3))
    for k in range(log.n):
        log.load_row(k, data)
        mujoco.mj_kinematics(m, data)
        out[k] = mass @ data.xipos / mass.sum()
    return out


def supporting(log: RunLog) -> np.ndarray:
    """(n, n_legs) bool: the leg carries load (spring compressed at least ``SUPPORT_COMPRESSION``) on a toe
    within ``SUPPORT_CLEARANCE`` of the floor."""
    return (log.toe_clearance() <= SUPPORT_CLEARANCE) & (log.spring_compression >= SUPPORT_COMPRESSION)


def support_margin(log: RunLog) -> np.ndarray:
    """(n,) distance of the COM's ground projection inside the convex hull of the supporting legs' toes, m
    (negative outside; -inf with fewer than three legs supporting)."""
    toes = log.toe_positions()[:, :, :2]
    contact = supporting(log)
    com = centre_of_mass(log)[:, :2]
    margin = np.full(log.n, np.inf)
    n_legs = toes.shape[1]
    for i, j in itertools.combinations(range(n_legs), 2):
        edge = toes[:, j] - toes[:, i]
        length = np.linalg.norm(edge, axis=1)
        # Signed distances to the line through toes i and j of the other supporting toes and of the COM.
        others = [k for k in range(n_legs) if k not in (i, j)]
        rel = toes[:, others] - toes[:, i][:, None, :]
        side = (edge[:, None, 0] * rel[:, :, 1] - edge[:, None, 1] * rel[:, :, 0]) / np.maximum(length, 1e-9)[:, None]
        down = contact[:, others]
        left = np.where(down, side > 1e-9, False).any(axis=1)
        right = np.where(down, side < -1e-9, False).any(axis=1)
        hull_edge = contact[:, i] & contact[:, j] & (left ^ right) & (length > 1e-9)
        c = com - toes[:, i]
        d = (edge[:, 0] * c[:, 1] - edge[:, 1] * c[:, 0]) / np.maximum(length, 1e-9)
        d = np.where(right, -d, d)     # positive on the side of the other toes
        margin = np.where(hull_edge, np.minimum(margin, d), margin)
    margin[contact.sum(axis=1) < 3] = -np.inf
    return margin


CRITERION = ("support polygon: at every instant of the measurement window at least three loaded legs "
             f"(spring compressed >= {SUPPORT_COMPRESSION * 1e3:g} mm, toe within {SUPPORT_CLEARANCE * 1e3:g} mm "
             "of the floor) and the whole robot's COM projected strictly inside the hull of their toes; no failure")
SWEEP_COLUMNS = ("period_s", "sweep_deg", "feasible", "speed_mps", "kinematic_speed_mps", "power_w",
                 "specific_resistance", "roll_range_deg", "pitch_range_deg", "min_legs_down", "min_support_margin_m",
                 "statically_stable", "note")


@dataclass(frozen=True)
class WalkSweepSettings(Settings):
    """§1.4's speed study: a grid of clock periods and stance sweeps at one duty factor and offset."""

    periods: tuple[float, ...] = setting((0.35, 0.4, 0.45, 0.5, 0.55, 0.6), "s", "clock periods", sep=",",
                                         metavar="S,S,...")
    sweeps: tuple[float, ...] = setting(tuple(math.radians(d) for d in (30, 35, 40, 45, 50, 60)), "rad",
                                        "stance sweep angles (below half a turn)", edge="deg", high=math.pi,
                                        high_open=True, sep=",",
                                        metavar="DEG,DEG,...")
    duty: float = setting(0.5, "", "duty factor of every walk (§1.4's stance as long as the recirculation)",
                          high=1.0, high_open=True)
    offset: float = setting(0.0, "rad", "mid-stance hip angle of every walk, + = toe behind the hip", edge="deg",
                            low=-math.pi / 2, high=math.pi / 2, high_open=True)
    duration: float = setting(6.0, "s", "simulated time per walk", high=MAX_DURATION_S)
    gains: WalkGains = setting(doc="the hips' PD gains (chosen)", default_factory=WalkGains, cli=False)

    def check(self, name: Namer) -> None:
        """At most ``MAX_GRID`` walks, each reaching a whole clock cycle after its settling time."""
        walks = len(self.periods) * len(self.sweeps)
        if walks > MAX_GRID:
            raise InputError(f"{name.of('periods')} x {name.of('sweeps')} has {walks} walks; allowed: at most "
                             f"{MAX_GRID}")
        needed = START_S + walk_time(max(self.periods), SETTLE_S)
        if self.duration < needed:
            raise InputError(f"{name.of('duration')} = {name.show('duration', self.duration)} is too short: the "
                             f"longest period's walk needs at least {needed:.4g} s ({START_S:g} s standing, then half "
                             f"a cycle to lift a tripod, {SETTLE_S:g} s settling and one whole cycle to measure)")

    def gaits(self) -> list[TripodGait]:
        """The grid's gaits, period by period."""
        return [TripodGait(period=period, duty=self.duty, sweep=sweep, offset=self.offset)
                for period, sweep in itertools.product(self.periods, self.sweeps)]

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        """At least one pair of the grid the hips can turn at their rated speed (Table 9)."""
        refusals = [gait_refusal(gait, params.motor.max_hip_speed) for gait in self.gaits()]
        if all(refusals):
            raise InputError(f"no (period, sweep) pair of the grid is feasible, e.g. {refusals[0]}")


def gait_refusal(gait: TripodGait, max_hip_speed: float) -> str | None:
    """Why the hips cannot walk ``gait`` at their rated speed (:class:`TripodWalk`'s checks), or None."""
    try:
        gait.validate(prefix="tripod gait ")
        gait.check_speed(max_hip_speed)
    except InputError as exc:
        return str(exc)
    return None


def walk_sweep(params: RobotParams, settings: WalkSweepSettings = WalkSweepSettings(), *, seed: int = 0,
               progress: Progress | None = None, workers: int = 1) -> WalkSweep:
    """Walk every (period, sweep) pair of the grid; a pair the hips cannot turn at their rated speed is listed
    as infeasible with the reason (InputError if no pair is feasible). Returns the rows and the fastest
    statically stable walk beside §1.4's prediction."""
    p = params
    gaits = settings.gaits()
    refusals = [gait_refusal(gait, p.motor.max_hip_speed) for gait in gaits]
    feasible = [WalkSettings(gait.period, gait.duty, gait.sweep, gait.offset, duration=settings.duration,
                             gains=settings.gains) for gait, why in zip(gaits, refusals) if why is None]
    summaries = []
    for first in range(0, len(feasible), BATCH):
        batch = feasible[first:first + BATCH]
        report = None if progress is None else (lambda done, first=first, n=len(batch):
                                                progress(first + done * n, len(feasible)))
        summaries.extend(summary for _, summary in walks(p, batch, seed=seed, workers=workers, progress=report))
    summaries.reverse()
    rows = []
    for gait, why in zip(gaits, refusals):
        row = {"period_s": gait.period, "sweep_deg": round(math.degrees(gait.sweep), 9), "duty": gait.duty,
               "offset_deg": math.degrees(gait.offset), "recirculation_speed_radps": gait.recirculation_speed}
        if why is not None:
            beyond = gait.recirculation_speed > p.motor.max_hip_speed
            row.update({"feasible": False, "note": f"recirculation {gait.recirculation_speed:.3g} rad/s above the rated "
                                                   f"{p.motor.max_hip_speed:g} rad/s" if beyond else why})
        else:
            summary = summaries.pop()
            row.update({"feasible": True, "speed_mps": summary.get("speed_mps", float("nan")),
                        "kinematic_speed_mps": summary["kinematic_speed_mps"],
                        "power_w": summary.get("power_w", float("nan")),
                        "specific_resistance": summary.get("specific_resistance", float("nan")),
                        "roll_range_deg": summary.get("roll_deg", {}).get("range", float("nan")),
                        "pitch_range_deg": summary.get("pitch_deg", {}).get("range", float("nan")),
                        "min_legs_down": summary.get("min_legs_down"),
                        "min_support_margin_m": summary.get("min_support_margin_m", float("nan")),
                        "statically_stable": summary.get("statically_stable", False),
                        "note": summary["failure"]})
        rows.append(row)
    stable = [r for r in rows if r.get("statically_stable") and math.isfinite(r["speed_mps"])]
    best = max(stable, key=lambda r: r["speed_mps"]) if stable else None
    no_load = no_load_hip_speed(p)
    if best is not None:
        sweep = math.radians(best["sweep_deg"])
        best = {**best, "limit_at_rated_speed_mps": recirculation_limit(sweep, settings.duty, p.leg.length,
                                                                        p.motor.max_hip_speed),
                "limit_at_no_load_speed_mps": recirculation_limit(sweep, settings.duty, p.leg.length, no_load)}
    thesis = {"speed_mps": THESIS_SPEED_MPS, "recirculation_s": THESIS_RECIRCULATION_S,
              "recirculation_limit_60deg_5revps_mps": recirculation_limit(math.radians(60), 0.5, p.leg.length,
                                                                         THESIS_LEG_SPEED)}
    return WalkSweep(rows, best, thesis, settings, seed, p.motor.max_hip_speed, no_load)


@dataclass
class WalkSweep(Result):
    """The sweep's rows (one per (period, sweep) pair), the fastest statically stable walk with §1.4's speed
    limit for its sweep, and §1.4's prediction; files: the table, its JSON and the speed map."""

    walks: list[dict]
    fastest_statically_stable: dict | None
    thesis: dict
    settings: WalkSweepSettings
    seed: int
    rated_hip_speed: float     # rad/s, motor.max_hip_speed
    no_load_hip_speed: float   # rad/s, no_load_hip_speed()
    folder: Path | None = None     # where write() put the files

    stem = "walk_sweep"
    columns = SWEEP_COLUMNS

    def to_json(self) -> dict:
        s = self.settings
        return {"rows": self.walks, "fastest_statically_stable": self.fastest_statically_stable, "criterion": CRITERION,
                "thesis": self.thesis,
                "settings": {"duty": s.duty, "offset_deg": math.degrees(s.offset), "duration_s": s.duration,
                             "settle_s": SETTLE_S, "start_s": START_S, "seed": self.seed,
                             "rated_hip_speed_radps": self.rated_hip_speed,
                             "no_load_hip_speed_radps": self.no_load_hip_speed}}

    def rows(self) -> list[dict]:
        return self.walks

    @property
    def title(self) -> str:
        s = self.settings
        return f"Tripod walks, duty {s.duty:g}, offset {math.degrees(s.offset):g} deg, {s.duration:g} s each"

    def write(self, out: Path | None) -> list[Path]:
        self.folder = out
        return super().write(out)

    def figures(self, out: Path | None) -> list[Path]:
        from rhex.plotting.walking import speed_map

        speed_map(self, out / "walk_sweep_speed.png")
        return [out / "walk_sweep_speed.png"]

    def report(self) -> str:
        best, thesis = self.fastest_statically_stable, self.thesis
        if best is None:
            verdict = "no walk of the grid was statically stable"
        else:
            verdict = (f"fastest statically stable walk: {best['speed_mps']:.3f} m/s at period {best['period_s']:g} s, "
                       f"sweep {best['sweep_deg']:g} deg, duty {self.settings.duty:g} ({best['power_w']:.0f} W, "
                       f"specific resistance {best['specific_resistance']:.2f}); §1.4 predicts "
                       f"~{thesis['speed_mps']:g} m/s")
        return "\n".join([super().report(), verdict, f"criterion: {CRITERION}",
                          f"wrote {self.folder}/walk_sweep.csv, walk_sweep.json and walk_sweep_speed.png"])


WALK = register(Experiment(
    name="walk",
    description="Start standing, walk the alternating tripod gait (Buehler clock, §1.3, Fig. 3; RHexLib's WalkMachine "
                "defaults unless given) and optionally stop back to standing; write the log (timeseries.parquet, "
                "or timeseries.csv with --format csv), run.json and figures of the leg angles and body motion.",
    settings=WalkSettings, run=walk, out="runs/walk", progress="s", partial_log=True))

WALK_SWEEP = register(Experiment(
    name="walk-sweep",
    description="Walk every (period, sweep) pair at one duty factor and offset; report speed, power, specific "
                "resistance, attitude and static stability (support polygon), and the fastest statically stable walk "
                "beside §1.4's ~0.7 m/s. Pairs the hips cannot turn at their rated speed are listed as infeasible.",
    settings=WalkSweepSettings, run=walk_sweep, out="runs/walk-sweep", progress="walk", batched=True))
