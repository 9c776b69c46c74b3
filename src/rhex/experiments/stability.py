"""Stability of the pronk, measured: the stride map, its fixed point and Floquet multipliers, the basin of
attraction, hops to failure on rough ground and recovery from a step. The thesis calls its open-loop gait
"marginally stable" (§4.8) and never measures it.

**The section.** A Poincaré section at the apex of flight: the body centre's vertical speed turning from up
to down with every toe off the ground (true contact, analysis only). The state there (``x``) is the body's
coordinates (:mod:`rhex.simulation.kicks`: height above the ground, forward speed, pitch, pitch rate; in 3D
also lateral speed, roll, roll rate and yaw rate) and the controller's carried state (its ``CARRIED``: none
for Table 7's machine, whose every phase starts from the last one's events; the closed loop's speed estimate,
speed integral, gyro pitch estimate, each group's theta_dot_1 and the scale pending for the back group). The legs, plant and sensors are not in
it: in flight the servo holds the legs to the controller's targets, so they follow the section's state. The
stride map P takes the state at one apex to the state at the next.

**Evaluating P** about the gait's own orbit. A reference run (the speed trials' seeded start,
:func:`rhex.experiments.speed_trials.trial_start`) pronks to its first apex after ``warm_up``; the first
control period past that apex is the kick period. Each evaluation reruns the reference to the bit and
kicks the state there by delta (:class:`rhex.simulation.kicks.Kick`): the legs, the plant, the sensors and
the controller's phase are the reference's, so every evaluation starts in the same phase. Its value is the
state at the next apex with the controller's legs in the same states as at the reference apex, at least
``EARLIEST`` of the reference's stride after the kick (a stride of Table 7's gait may hold two flights, one
of them barely rising: a kick can give it an apex, which is not the stride's), the same time ``tau`` past
the apex as the kick period is past the reference's (on the line through the two periods about the apex); the controller's carried state
is read after the run stops there. The evaluations of one step run as one batch.

**Fixed point** by shooting: Newton on F(delta) = P(x0 + delta) - (x0 + delta), until every component of F
is within ``SHOOTING_TOL`` of its step (``STEPS``), for at most ``newton`` steps of at most ``TRUST``
steps each (halved until F shrinks). The Jacobian J is fitted column by column to the point and kicks along
one coordinate of ``OFFSETS`` steps (``h``: +-1 to 3 steps; ``2h``: +-2 to 6), each entry by the median of
the slopes between pairs (Theil and Sen's line, which a minority of outliers does not move). The map is not
smooth everywhere: the controller acts at 1 kHz and a touchdown detector may fire on one toe bounce or the
next, so its values scatter about the line (reported: the median distance, in steps, and the values over
``OUTLIER_STEPS`` off it, on another branch of the map); a kick whose stride is more than ``SAME_STRIDE``
longer or shorter than the point's ended at another apex and is left out. The **Floquet
multipliers** are J's eigenvalues, each eigenvector named by its largest component in units of the steps.
**Converged**: the multipliers of the fits at h and 2h (by modulus, in order) agree within
``MULTIPLIER_TOL`` each. Where fewer than two of a coordinate's kicks at the reference apex end their stride
at the same apex, the map has no Jacobian there: the analysis says so (JSON ``map_undefined``), reports no
fixed point and no multipliers, and measures the rest about the reference apex.

**Basin.** Kicks from the fixed point over a grid on each slice of ``SLICES`` (height +-3 cm by forward
speed +-0.4 m/s; pitch +-10 deg by pitch rate +-100 deg/s); a point succeeds when the robot pronks
``basin_time`` on with no fall and no toe stub (the speed trials' criteria, :mod:`rhex.experiments.gait`).
A point whose kick puts a toe into the ground is infeasible and not counted. The grid's centre is the fixed
point itself: where it fails too, the gait's orbit holds a stub or a fall, and the fraction says so.

**Hops to failure** on rough ground of ``ROUGH_CM`` RMS: ``rough_runs`` terrains (seeds 0, 1, ...), one run
each from standing (:func:`rhex.experiments.robustness.outcome`), simulated side by side; a run that pronks
to its end counts its hops there (censored: the mean is then a lower bound).

**Step recovery.** The reference run on a course with a ``STEP_CM`` step up ``STEP_AHEAD`` ahead of the
reference apex: the hops from the first apex with the body centre past the step until an apex whose every
body coordinate is within 5 % of the fixed point, or within 3 standard deviations of the unkicked gait's own apex-to-apex
scatter after the reference apex where that is wider (a noisy gait cannot come closer); and how many apexes
past the step lie outside that band (none: the step did not move the gait out of its own scatter).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.stats import theilslopes

from rhex.control.closed_loop import ClosedLoopSettings
from rhex.control.interface import Controller
from rhex.errors import ExperimentFailed, InputError
from rhex.experiments.contract import Experiment, Progress, Result, level_floor_only, register
from rhex.experiments.gait import Hops, describe_failure, failure
from rhex.experiments.robustness import BIAS_REST, Case, closed_loop_only, controller, outcome, without_commands
from rhex.experiments.speed_trials import TrialSettings, trial_start
from rhex.model import MODEL_KINDS
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BodyState, InitialState, Run, RunLog, fitted_sensors, run_batch, run_groups
from rhex.simulation.kicks import Kick, body_coordinates, coordinates

CONTROLLERS = ("table7", "closed-loop")
# difference steps (chosen: a fifteenth of the basin's half-widths for the body; about 1 % of their range for
# the closed loop's states), SI
STEPS = {"height": 0.002, "forward_speed": 0.4 / 15, "lateral_speed": 0.4 / 15, "roll": math.radians(10) / 15,
         "pitch": math.radians(10) / 15, "roll_rate": math.radians(100) / 15, "pitch_rate": math.radians(100) / 15,
         "yaw_rate": math.radians(100) / 15, "speed_estimate": 0.01, "speed_integral": 0.003,
         "pitch_estimate": 0.003, "front_speed_1": 0.05, "back_speed_1": 0.05, "pending_scale": 0.003,
         "level_force_x": 0.03, "level_force_z": 0.03}      # the fusion's, m/s^2: about g times the pitch estimate's
SLICES = ((("height", 0.03), ("forward_speed", 0.4)), (("pitch", math.radians(10)), ("pitch_rate", math.radians(100))))
OFFSETS = ((-3, -2, -1, 1, 2, 3), (-6, -4, -2, 2, 4, 6))   # kicks per coordinate, in steps, of the fits at h and 2h
EARLIEST = 0.75         # of the reference stride: an apex sooner after the kick is a flight within the stride
OUTLIER_STEPS = 3.0      # a kick's value this many steps off its fitted line is another branch of the map (chosen)
SAME_STRIDE = 0.05       # s: a kicked stride this much longer or shorter than the point's ended at another apex
SHOOTING_TOL = 1.0       # of a difference step: the fixed point's residual (chosen: the map's values scatter a
                         # step or two about their fit)
TRUST = 3.0              # difference steps: a Newton step's largest move in any coordinate (chosen)
HALVINGS = 2             # of a Newton step that does not lower the residual
MULTIPLIER_TOL = 0.1     # |lambda| from the fits at h and 2h agree this well (chosen)
ROUGH_CM = (0.5, 1.0, 2.0)   # the rough grounds, cm RMS
STEP_CM = 1.0                # the single step, cm
STEP_AHEAD = 0.3             # m beyond the reference apex's body centre (chosen: the next stance's toes land on it)
RECOVERY = 0.05              # of the fixed point's value (the 5 %)
SCATTER_SIGMAS = 3.0         # of the unkicked gait's apex scatter: the recovery band's floor
NEXT_APEX_WITHIN = 2.0       # s after a kick: no apex by then, no stride


@dataclass(frozen=True)
class StabilitySettings(Settings):
    """The gait analysed (controller, model, commanded speed) and the size of each study."""

    controller: str = setting("table7", "", "table7: the thesis's open-loop pronk (§4.5-4.6); closed-loop: "
                              "rhex.control.closed_loop", choices=CONTROLLERS)
    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    speed: float | None = setting(None, "m/s", "closed loop: the commanded forward speed (default 1 m/s)",
                                  optional=True, low=0.0, high=2.0)
    closed_loop: ClosedLoopSettings = setting(doc="the closed loop's gains (rhex.control.closed_loop); --speed gives "
                                                  "its command", default_factory=ClosedLoopSettings, cli=False)
    warm_up: float = setting(5.0, "s", "the reference apex is the first after this much of the run (chosen: past "
                             "the start-up's 2.5 s cap)", low=3.0, low_open=False, high=60.0, metavar="S")
    newton: int = setting(6, "", "most Newton steps of the shooting (0: the map's fit at the reference apex only)",
                          low=0, low_open=False, high=20)
    grid: int = setting(7, "", "basin grid points per axis of each slice (odd: the fixed point is on it)", low=3,
                        low_open=False, high=21)
    basin_time: float = setting(5.0, "s", "a basin point succeeds pronking this long after its kick (chosen: about "
                                "20 hops)", low=1.0, low_open=False, high=60.0, metavar="S")
    rough_runs: int = setting(10, "", "terrains per rough-ground level", low=1, low_open=False, high=200)
    rough_duration: float = setting(20.0, "s", "each rough-ground run's length", low=5.0, low_open=False, high=60.0,
                                    metavar="S")

    def check(self, name: Namer) -> None:
        if self.grid % 2 == 0:
            raise InputError(f"{name.of('grid')} = {self.grid}: allowed: an odd number (the fixed point on the grid)")
        closed_loop_only(self, name)

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        level_floor_only(params, "the analysis sets its own grounds")

    def to_dict(self) -> dict:
        return without_commands(super().to_dict())


@dataclass(frozen=True)
class Gait:
    """The gait under analysis: robot, model, controller (of a run starting at a time), seed."""

    params: RobotParams
    model: str
    closed: bool
    speed: float
    seed: int
    workers: int
    loop: ClosedLoopSettings = ClosedLoopSettings()     # the closed loop's gains

    def controller(self, params: RobotParams, start: float) -> Controller:
        case = Case("stability", "stability", speed=self.speed if self.closed else None)
        return controller(params, case, start, self.closed, self.loop)

    def run(self, params: RobotParams, duration: float, *, kick: Kick | None = None,
            stop: Callable[[BodyState, float], bool] | None = None, controller: Controller | None = None) -> Run:
        """The reference run's set-up (seeded start, its controller or ``controller``), ``duration`` s, kicked and
        stopped."""
        start, initial = self.start
        c = self.controller(params, start) if controller is None else controller
        return Run(c, duration, initial, stop, seed=self.seed, kick=kick, **fitted_sensors(c))

    @property
    def start(self) -> tuple[float, InitialState]:
        start, initial = trial_start(TrialSettings(), 0, self.seed, self.model)
        return start + (BIAS_REST if self.closed else 0.0), initial


class ApexStop:
    """A stop condition: after ``after`` s, a touchdown, then the first period past an apex (vertical speed turned
    from up to down with every toe in the air since the period before), from ``earliest`` s on, with
    ``controller``'s legs in ``phase`` (their states, None: any); keeps the live state there (qpos, qvel), which
    the log's last row precedes."""

    def __init__(self, after: float, controller: Controller | None = None, phase: np.ndarray | None = None,
                 earliest: float = 0.0):
        self.after, self.controller, self.phase, self.earliest = after, controller, phase, earliest
        self.touched, self.rising, self.state = False, False, None

    def __call__(self, body: BodyState, t: float) -> bool:
        if t <= self.after:
            return False
        airborne = bool(np.all(body.toe_clearance > 0.0))
        self.touched |= not airborne
        if self.touched and self.rising and airborne and body.vertical_speed <= 0.0 and t >= self.earliest and \
                (self.phase is None or np.array_equal(self.controller.leg_state, self.phase)):
            self.state = body.snapshot()
            return True
        self.rising = airborne and body.vertical_speed > 0.0
        return False


def apex_state(log: RunLog, stop: ApexStop, tau: float) -> tuple[np.ndarray, float]:
    """The body coordinates ``tau`` s past the apex a stopped run ended at, and the apex time (s): the crossing of
    zero vertical speed and the coordinates on the line through the log's last row and the stop's live state
    (at most a period past the latter)."""
    qpos, qvel = stop.state
    last = log.body_coordinates()[-1]
    after = body_coordinates(log.robot, qpos[None], qvel[None])[0]
    vz0, vz1 = log.body_pose()["vz_mps"][-1], qvel[log.robot.kind.vertical_dof]
    crossing = (log.n - 1 + vz0 / (vz0 - vz1)) * log.period
    s = (crossing + tau) / log.period - (log.n - 1)
    return last + (after - last) * s, crossing


def row_apexes(log: RunLog, start: int, phase: np.ndarray, stride: float = 0.0) -> list[tuple[float, int]]:
    """The apexes of a run's log from row ``start`` with the controller's legs in ``phase``, each at least
    ``EARLIEST`` of ``stride`` (s) after the one before: (the zero crossing's time s, the first row past it)."""
    vz = log.body_pose()["vz_mps"]
    airborne = ~log.contact().any(axis=1)
    rows = np.flatnonzero((vz[:-1] > 0) & (vz[1:] <= 0) & airborne[:-1] & airborne[1:]) + 1
    found: list[tuple[float, int]] = []
    for k in rows[(rows > start) & np.all(log.leg_state[rows - 1] == phase, axis=1)]:
        t = (k - 1 + vz[k - 1] / (vz[k - 1] - vz[k])) * log.period
        if not found or t >= found[-1][0] + EARLIEST * stride:
            found.append((t, int(k)))
    return found


@dataclass
class Section:
    """The section's coordinates (body, then the controller's carried state), their difference steps, the
    reference apex: its kick period's time and state ``x0``, and tau, how far past the apex that period is."""

    names: tuple[str, ...]
    n_body: int
    steps: np.ndarray
    kick_time: float
    tau: float
    x0: np.ndarray
    phase: np.ndarray     # the controller's leg states at the apex (the map's next apex is in the same phase)
    stride: float         # s, the reference gait's median time between apexes in that phase

    def kick(self, delta: np.ndarray) -> Kick:
        pairs = tuple(zip(self.names, (float(d) for d in delta)))
        return Kick(self.kick_time, pairs[: self.n_body], pairs[self.n_body:])


def find_section(gait: Gait, warm_up: float) -> Section:
    """The reference run to its first apex after ``warm_up`` s: the section there."""
    stop = ApexStop(warm_up)
    run = gait.run(gait.params, warm_up + NEXT_APEX_WITHIN, stop=stop)
    (log,) = run_batch(gait.params, gait.model, [run])
    if stop.state is None:
        raise ExperimentFailed(f"the reference run has no apex of flight between {warm_up:g} and "
                               f"{warm_up + NEXT_APEX_WITHIN:g} s ({describe_failure(failure(log)) or 'no flight'})")
    kick_time = log.n * log.period
    _, crossing = apex_state(log, stop, 0.0)
    names = coordinates(log.robot) + run.controller.CARRIED
    qpos, qvel = stop.state
    x0 = np.concatenate([body_coordinates(log.robot, qpos[None], qvel[None])[0], run.controller.carried()])
    phase = log.leg_state[log.n - 1].copy()
    (free,) = run_batch(gait.params, gait.model, [gait.run(gait.params, kick_time + NEXT_APEX_WITHIN)])
    times = [t for t, _ in row_apexes(free, int(round((warm_up - 3.0) / free.period)), phase)]
    if len(times) < 2:
        raise ExperimentFailed(f"the reference run has fewer than two apexes in the phase of its apex at "
                               f"{crossing:.3f} s: no stride to map")
    return Section(names, len(coordinates(log.robot)), np.array([STEPS[n] for n in names]), kick_time,
                   kick_time - crossing, x0, phase, float(np.median(np.diff(times))))


def stride_maps(gait: Gait, section: Section, deltas: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """P(x0 + delta) for each row of ``deltas`` (one batch) and the stride's time (s, kick to next apex), NaN where
    a kicked robot found no next apex; and, per row, why not ("" where it did)."""
    runs, stops = [], []
    for d in deltas:
        c = gait.controller(gait.params, gait.start[0])
        stops.append(ApexStop(section.kick_time, c, section.phase, section.kick_time + EARLIEST * section.stride))
        runs.append(gait.run(gait.params, section.kick_time + NEXT_APEX_WITHIN, kick=section.kick(d), stop=stops[-1],
                             controller=c))
    logs = run_batch(gait.params, gait.model, runs, workers=gait.workers)
    out, stride, why = np.full(deltas.shape, np.nan), np.full(len(deltas), np.nan), []
    for i, (log, stop, run) in enumerate(zip(logs, stops, runs)):
        if stop.state is None:
            why.append(describe_failure(failure(log, after=section.kick_time)) or
                       f"no apex within {NEXT_APEX_WITHIN:g} s of the kick")
            continue
        body, crossing = apex_state(log, stop, section.tau)
        out[i] = np.concatenate([body, run.controller.carried()])
        stride[i] = crossing + section.tau - section.kick_time
        why.append("")
    return out, stride, why


def jacobians(gait: Gait, section: Section, delta: np.ndarray) -> dict:
    """About x0 + delta, one batch: P there; the Jacobian fitted at each size of ``OFFSETS`` (module docstring)
    with its values' median distance from the fit (in steps, the largest over the coordinates); how many values
    lie over ``OUTLIER_STEPS`` off it, and how many kicks ended their stride elsewhere."""
    d, h = delta.size, section.steps
    offsets = sorted({o for size in OFFSETS for o in size})
    rows = [delta] + [delta + o * h[j] * np.eye(d)[j] for j in range(d) for o in offsets]
    values, stride, why = stride_maps(gait, section, np.array(rows))
    if why[0]:
        raise ExperimentFailed(f"the stride map is not defined at the point: {why[0]}")
    same = np.abs(stride - stride[0]) <= SAME_STRIDE          # NaN (no apex) compares False
    fits, scatter, outliers = [], [], []
    for size in OFFSETS:
        jac, spread, off = np.zeros((d, d)), 0.0, 0
        for j in range(d):
            at = [(1 + j * len(offsets) + offsets.index(o), o) for o in size]
            used = [(0, 0.0)] + [(i, o) for i, o in at if same[i]]
            if len(used) < 3:
                raise ExperimentFailed(f"the stride map is not defined about the point: kicks of {section.names[j]} "
                                       f"end the stride elsewhere ({why[at[0][0]] or 'at another apex'})")
            x = np.array([o for _, o in used]) * h[j]
            y = values[[i for i, _ in used]]
            for out in range(d):
                slope, intercept = theilslopes(y[:, out], x)[:2]
                jac[out, j] = slope
                misfit = (y[:, out] - slope * x - intercept) / h[out]
                off += int(np.sum(np.abs(misfit) > OUTLIER_STEPS))
                spread = max(spread, float(np.median(np.abs(misfit))))
        fits.append(jac)
        scatter.append(spread)
        outliers.append(off)
    return {"value": values[0], "jac": fits[0], "jac2": fits[1], "scatter_steps": scatter, "outliers": outliers,
            "left_out": int(np.sum(~same[1:]))}


def multipliers(jac: np.ndarray, section: Section) -> list[dict]:
    """J's eigenvalues, largest modulus first, each with its eigenvector's largest component (in steps) named."""
    scaled = jac * section.steps[None, :] / section.steps[:, None]       # J in units of the steps
    values, vectors = np.linalg.eig(scaled)
    order = np.argsort(-np.abs(values), kind="stable")
    return [{"abs": float(abs(values[i])), "re": float(values[i].real), "im": float(values[i].imag),
             "direction": section.names[int(np.argmax(np.abs(vectors[:, i])))]} for i in order]


def shoot(gait: Gait, section: Section, newton: int = 6) -> dict:
    """The fixed point by Newton's method on the stride map (module docstring), and its multipliers. A step is at
    most ``TRUST`` difference steps in any coordinate, and halved (up to ``HALVINGS`` times) until it lowers the
    residual with the map defined about it; the search stops when no step does. Where the map is not defined at
    the reference apex, :func:`undefined_map`."""
    delta, eye = np.zeros(section.x0.size), np.eye(section.x0.size)

    def evaluate(at: np.ndarray) -> tuple[float, np.ndarray, dict]:
        fit = jacobians(gait, section, at)
        residual = fit["value"] - (section.x0 + at)
        return float(np.max(np.abs(residual) / section.steps)), residual, fit

    try:
        size, residual, fit = evaluate(delta)
    except ExperimentFailed as failed:
        return undefined_map(section, str(failed))
    history = [size]
    for _ in range(newton):
        if size <= SHOOTING_TOL:
            break
        step = -np.linalg.solve(fit["jac"] - eye, residual)
        step *= min(1.0, TRUST / float(np.max(np.abs(step) / section.steps)))
        for _ in range(HALVINGS + 1):
            try:
                trial = evaluate(delta + step)
            except ExperimentFailed:
                trial = None
            if trial is not None and trial[0] < size:
                break
            step /= 2.0
        else:
            break
        delta = delta + step
        size, residual, fit = trial
        history.append(size)
    one, two = multipliers(fit["jac"], section), multipliers(fit["jac2"], section)
    gap = max(abs(a["abs"] - b["abs"]) for a, b in zip(one, two))
    return {"delta": delta, "x": section.x0 + delta, "found": size <= SHOOTING_TOL, "residual_steps": history,
            "multipliers": one, "multipliers_2h": two, "gap": gap, "converged": gap <= MULTIPLIER_TOL,
            "scatter_steps": fit["scatter_steps"], "outliers": fit["outliers"], "left_out": fit["left_out"],
            "undefined": ""}


def undefined_map(section: Section, why: str) -> dict:
    """The shooting's result where the stride map has no Jacobian at the reference apex (``why``): no fixed point and
    no multipliers; the basin and the step are then measured about the reference apex."""
    return {"delta": np.zeros(section.x0.size), "x": section.x0.copy(), "found": False, "residual_steps": [],
            "multipliers": [], "multipliers_2h": [], "gap": None, "converged": False, "scatter_steps": [],
            "outliers": [], "left_out": 0, "undefined": why}


def basin(gait: Gait, section: Section, delta: np.ndarray, settings: StabilitySettings) -> dict:
    """Success over each slice's grid of kicks from the fixed point (module docstring)."""
    axis = np.linspace(-1.0, 1.0, settings.grid)
    points, runs = [], []
    for (a, span_a), (b, span_b) in SLICES:
        for u in axis:
            for v in axis:
                kick = delta.copy()
                kick[section.names.index(a)] += u * span_a
                kick[section.names.index(b)] += v * span_b
                points.append((a, b, u * span_a, v * span_b))
                runs.append(gait.run(gait.params, section.kick_time + settings.basin_time, kick=section.kick(kick)))
    logs = run_batch(gait.params, gait.model, runs, workers=gait.workers)
    k = int(round(section.kick_time / logs[0].period))
    slices = {}
    for (a, b, da, db), log in zip(points, logs):
        entry = slices.setdefault(f"{a}/{b}", {"x": a, "y": b, "points": []})
        feasible = bool(log.n > k and np.all(log.toe_clearance()[k] > 0.0))
        found = failure(log, after=section.kick_time) if feasible else None
        entry["points"].append({"dx": da, "dy": db, "feasible": feasible,
                                "success": feasible and found is None and log.complete,
                                "failure": describe_failure(found)})
    for entry in slices.values():
        feasible = [p for p in entry["points"] if p["feasible"]]
        entry["fraction"] = sum(p["success"] for p in feasible) / len(feasible) if feasible else None
    counted = [p for e in slices.values() for p in e["points"] if p["feasible"]]
    centre = next(p for p in next(iter(slices.values()))["points"] if p["dx"] == 0.0 and p["dy"] == 0.0)
    return {"fraction": sum(p["success"] for p in counted) / len(counted) if counted else None,
            "fixed_point": {"success": centre["success"], "failure": centre["failure"]},
            "slices": list(slices.values())}


def hops_to_failure(gait: Gait, settings: StabilitySettings) -> list[dict]:
    """Mean hops to failure from standing on each rough ground, one terrain seed per run (module docstring)."""
    start, initial = gait.start
    groups, keys = [], []
    for rms in ROUGH_CM:
        for seed in range(settings.rough_runs):
            p = gait.params.with_overrides({"ground.terrain": f"rough:{rms:g}:{seed}"})
            c = gait.controller(p, start)
            run = Run(c, settings.rough_duration, initial, seed=gait.seed * 1000 + seed, **fitted_sensors(c))
            groups.append((p, gait.model, [run]))
            keys.append((rms, p))
    logs = run_groups(groups, workers=gait.workers)
    rows = []
    for rms in ROUGH_CM:
        found = [outcome(group[0], start, p) | {"hops": len(Hops.of(group[0], start).stance)}
                 for group, (r, p) in zip(logs, keys) if r == rms]
        hops = [o["hops_to_failure"] if o["hops_to_failure"] is not None else o["hops"] for o in found]
        rows.append({"rough_cm": rms, "mean": float(np.mean(hops)), "runs": len(found),
                     "censored": sum(o["success"] for o in found)})
    return rows


def step_recovery(gait: Gait, section: Section, fixed: np.ndarray, duration: float) -> dict:
    """Hops from the first apex past a ``STEP_CM`` step until one within the recovery band of the fixed point, and
    how many of the apexes past it (to a failure) lie outside the band."""
    n_body = section.n_body
    (flat,) = run_batch(gait.params, gait.model, [gait.run(gait.params, section.kick_time + duration)])
    x_step = float(flat.body_pose()["x_m"][int(round(section.kick_time / flat.period))]) + STEP_AHEAD
    start = int(round(section.kick_time / flat.period))
    times = [t + section.tau for t, _ in row_apexes(flat, start, section.phase, section.stride)]
    scatter = np.std(coordinates_at(flat, np.array(times)), axis=0) if times else np.zeros(n_body)  # no apex: 5 % alone
    band = np.maximum(RECOVERY * np.abs(fixed[:n_body]), SCATTER_SIGMAS * scatter)
    p = gait.params.with_overrides({"ground.terrain": f"step:{STEP_CM:g}@{x_step:.3f}"})
    (log,) = run_batch(p, gait.model, [gait.run(p, section.kick_time + duration)])
    found = failure(log, after=section.kick_time)
    x = log.body_pose()["x_m"]
    on_step = [(t, k) for t, k in row_apexes(log, start, section.phase, section.stride) if x[k] > x_step]
    times = np.array([t + section.tau for t, _ in on_step if found is None or t <= found[0]])
    within = np.all(np.abs(coordinates_at(log, times) - fixed[:n_body]) <= band, axis=1).tolist()
    return {"step_cm": STEP_CM, "at_m": x_step, "band": dict(zip(section.names, band.tolist())),
            "hops": within.index(True) if True in within else None, "apexes_outside": within.count(False),
            "apexes": len(within), "failure": describe_failure(found)}


def coordinates_at(log: RunLog, times: np.ndarray) -> np.ndarray:
    """(len(times), d) the body coordinates at ``times`` (s), each linear between the log's two rows about it."""
    coordinates = log.body_coordinates()
    k = np.minimum((times / log.period).astype(int), log.n - 2)
    s = (times / log.period - k)[:, None]
    a, b = coordinates[k], coordinates[k + 1]
    return a + (b - a) * s


def stability(params: RobotParams, settings: StabilitySettings = StabilitySettings(), *, seed: int = 0,
              progress: Progress | None = None, workers: int = 1) -> Stability:
    """The analysis of one gait (module docstring)."""
    closed = settings.controller == "closed-loop"
    gait = Gait(params, settings.model, closed, 1.0 if settings.speed is None else settings.speed, seed, workers,
                settings.closed_loop)
    wall: dict[str, float] = {}
    began = time.perf_counter()

    def stage(name: str, result):
        wall[name] = time.perf_counter() - began - sum(wall.values())
        if progress is not None:
            progress(len(wall), 5)
        return result

    section = stage("section", find_section(gait, settings.warm_up))
    shot = stage("shooting", shoot(gait, section, settings.newton))
    basin_result = stage("basin", basin(gait, section, shot["delta"], settings))
    rough = stage("hops_to_failure", hops_to_failure(gait, settings))
    step = stage("step_recovery", step_recovery(gait, section, shot["x"], settings.basin_time))
    return Stability(settings, seed, section, shot, basin_result, rough, step, wall)


@dataclass
class Stability(Result):
    """The analysis (module docstring); files: the table of multipliers, the JSON and three figures."""

    settings: StabilitySettings
    seed: int
    section: Section
    shot: dict
    basin: dict
    rough: list[dict]
    step: dict
    wall_s: dict[str, float]     # each stage's wall time, s

    stem = "stability"
    columns = ("abs", "re", "im", "direction")

    @property
    def title(self) -> str:
        s = self.settings
        return f"Floquet multipliers of the {s.controller} pronk ({s.model} model) at its stride map's fixed point"

    def to_json(self) -> dict:
        shot, s = self.shot, self.settings
        return {"controller": s.controller, "model": s.model, "section": list(self.section.names),
                "fixed_point": dict(zip(self.section.names, shot["x"].tolist())),
                "found": shot["found"], "residual_steps": shot["residual_steps"],
                "multipliers": shot["multipliers"],
                "max_abs": shot["multipliers"][0]["abs"] if shot["multipliers"] else None,
                "map_undefined": shot["undefined"], "converged": shot["converged"], "multipliers_2h": shot["multipliers_2h"],
                "convergence_gap": shot["gap"], "fit_scatter_steps": shot["scatter_steps"], "fit_outliers": shot["outliers"],
                "kicks_left_out": shot["left_out"], "steps": dict(zip(self.section.names, self.section.steps.tolist())),
                "stride_s": self.section.stride, "basin": self.basin, "hops_to_failure": self.rough,
                "step_recovery_hops": self.step["hops"], "step_recovery": self.step,
                "wall_s": self.wall_s, "settings": s.to_dict(), "seed": self.seed}

    def rows(self) -> list[dict]:
        return self.shot["multipliers"]

    def report(self) -> str:
        shot = self.shot
        lines = [super().report(), "",
                 f"no multipliers: {shot['undefined']} (the basin and the step about the reference apex)"
                 if shot["undefined"] else
                 f"max |lambda| {shot['multipliers'][0]['abs']:.3f}; "
                 f"{'converged' if shot['converged'] else 'NOT converged'} (the fits at h and 2h differ by "
                 f"{shot['gap']:.3f} in |lambda|, tolerance {MULTIPLIER_TOL:g}; the map's values lie a median "
                 f"{shot['scatter_steps'][0]:.2f} steps off the fit, {shot['outliers'][0]} over {OUTLIER_STEPS:g}); "
                 f"fixed point "
                 f"{'found' if shot['found'] else 'NOT found'} (residual {shot['residual_steps'][-1]:.2f} steps)",
                 f"basin fraction {_show(self.basin['fraction'])} "
                 "(" + ", ".join(f"{e['x']}/{e['y']} {_show(e['fraction'])}" for e in self.basin["slices"]) + ")"
                 + ("" if self.basin["fixed_point"]["success"] else
                    f"; the fixed point itself fails: {self.basin['fixed_point']['failure']}"),
                 "hops to failure: " + ", ".join(f"{r['rough_cm']:g} cm {r['mean']:.1f} ({r['censored']} of "
                                                 f"{r['runs']} to the end)" for r in self.rough),
                 f"step recovery ({STEP_CM:g} cm up): "
                 f"{'not within the band' if self.step['hops'] is None else str(self.step['hops']) + ' hops'} "
                 f"({self.step['apexes_outside']} of {self.step['apexes']} apexes past it outside the band)"
                 f"{'; ' + self.step['failure'] if self.step['failure'] else ''}",
                 "wall time: " + ", ".join(f"{name} {t:.0f} s" for name, t in self.wall_s.items())]
        return "\n".join(lines)

    def figures(self, out: Path | None) -> list[Path]:
        if out is None:
            return []
        from rhex.plotting.stability import basin_slices, hops_figure, unit_circle

        paths = [out / "multipliers.png", out / "basin.png", out / "hops_to_failure.png"]
        converged = ("the map not defined" if self.shot["undefined"] else
                     "converged" if self.shot["converged"] else "not converged")
        unit_circle(self.shot["multipliers"], self.shot["multipliers_2h"], paths[0], f"{self.title} ({converged})")
        basin_slices(self.basin, paths[1])
        hops_figure(self.rough, paths[2])
        return paths


def _show(fraction: float | None) -> str:
    return "-" if fraction is None else f"{fraction:.2f}"


EXPERIMENT = register(Experiment(
    name="stability",
    description="Stability of the pronk (module rhex.experiments.stability): the stride map at the apex of flight, "
                "its fixed point by shooting and its Floquet multipliers (with a convergence check), the basin of "
                "attraction over apex kicks, mean hops to failure on 0.5, 1 and 2 cm RMS rough ground, and the "
                "hops to recover from a 1 cm step.",
    settings=StabilitySettings, run=stability, legs="four-bar", out="runs/stability", progress="stage",
    batched=True))
