"""Gait figures of a pronking run from its log: hops, stance and flight times, speed, power, ε, failures.

A *stance* is an interval with any toe on the floor, a *flight* one with none
(true contact: analysis only, never shown to the controller); airborne gaps
shorter than 15 ms are a toe bouncing or dragging, not a flight, and count as
stance. Specific resistance is ε = P / (m g v) (§4.8) with P the mean
electrical power the battery delivers, m the robot's total mass and v the
mean forward speed.

A *toe stub* is what the thesis's observers would call one (§4.6: "without
visible toe stubbing"): a toe touching the floor while its leg swings forward
(retraction), at a cost to the body's forward speed of more than 0.15 m/s.
Brief dragging of the back legs, which the thesis's own Table 7 tuning
produced (§4.6), costs a few cm/s and does not count.

The *start-up* (:class:`StartUp`) is the robot getting from standing into its
gait: its first hops push off from rest, it stumbles (toe stubs in the first
hops are the rule), and a stumble stretches a stance to several hundred ms.
It lasts from the gait's start until the hops have settled: the touchdown
that begins SETTLE_HOPS clean hops in a row (about 1 s, one cycle of the
gait's hops, which repeat every four or five). A clean hop's stance lasts at
most SETTLE_STANCE times Eq. 20's spring-mass stance time pi*sqrt(m/k) (84 ms
for RHex): a bounce on the legs' springs, not a push from rest or a stumble;
and no toe stubs and the body does not fall in it or in the flight after it.
Stance time is the measure because it is the one a start-up stretches: apex
heights and flight times vary by a factor of two within the settled gait, so
a band on them would not close. If the hops do not settle within a fixed cap
the start-up ends there, so a gait that never settles is judged as a steady
gait. Stubs, falls and missed touchdowns before the start-up's end (standing,
before the gait starts, included) are start-up events; a pronking run's
``failure`` is one of its steady gait.

A leg's *retraction clearance* (:func:`retraction_clearance`) is how far its toe stays off the ground as the leg
swings forward: its height as it passes under the hip, and how much of the ground it passes over lower than a
step. A toe stands on the ground through its stance, so its path covers the whole course, and the fraction of
that ground it passes lower than h (on the ground, dragging or sliding, counting as 0) is the chance that a step
h high, at a random place, meets that toe below its top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rhex.errors import SimulationDiverged
from rhex.experiments.statistics import mean_std
from rhex.model import slip
from rhex.series import intervals, merge_gaps
from rhex.simulation import RunLog

# Chosen thresholds (the thesis judged its trials by eye, §4.6):
FLIP_PITCH = math.radians(45.0)      # beyond this the robot has flipped or nose-dived (pronking pitch stays within ~10 deg)
MIN_FLIGHT = 0.015                   # s: shorter airborne gaps are contact flicker (a toe bouncing or dragging)
SWING_SPEED = -2.0                   # rad/s: a leg turning back this fast is retracting (stance sweeps forwards)
STUB_SPEED_LOSS = 0.15               # m/s lost during a retracting toe's contact: a stub (dragging costs ~0.05, stubs 0.5)
FALL_GAP = 0.1                       # s: the body touching the floor again sooner is the same fall (chosen: half a hop)
SETTLE_HOPS = 5                      # clean hops in a row end the start-up (chosen: ~1 s, a cycle of the gait's hops)
SETTLE_STANCE = 3.0                  # of Eq. 20's stance time: a clean hop's longest (settled <= 2.8, start-up >= 3.1)
LOW_TRACK = (0.01, 0.02)             # m: the heights the retraction clearance's ground fractions are below (the
                                     # robustness cases' 1 cm RMS rough ground and 2 cm steps)


def crossing_time(time: np.ndarray, values: np.ndarray, k: int, level: float = 0.0) -> float:
    """The instant (s) ``values`` crosses ``level`` between rows k-1 and k, interpolated linearly
    (``time[0]`` if k is 0)."""
    if k == 0:
        return float(time[0])
    a, b = values[k - 1], values[k]
    return float(time[k - 1] + (time[k] - time[k - 1]) * (level - a) / (b - a))


@dataclass(frozen=True)
class Hops:
    """Stance and flight phases of the whole robot, from the first complete stance on."""

    stance: list[tuple[int, int]]
    flight: list[tuple[int, int]]

    @classmethod
    def of(cls, log: RunLog, start: float = 0.0) -> "Hops":
        runs = merge_gaps(log.contact().any(axis=1), int(round(MIN_FLIGHT / log.period)))
        first = int(round(start / log.period))
        stance = [(a, b) for a, b in runs if a > first and b < log.n]
        flight = [(b1, a2) for (_, b1), (a2, _) in zip(runs, runs[1:]) if b1 > first]
        return cls(stance, flight)

    def stance_times(self, period: float) -> np.ndarray:
        return np.array([(b - a) * period for a, b in self.stance])

    def flight_times(self, period: float) -> np.ndarray:
        return np.array([(b - a) * period for a, b in self.flight])


@dataclass(frozen=True)
class StartUp:
    """The start-up of a pronking run (module docstring): from ``gait_start`` to ``end`` (s); ``settled``: its hops
    settled at ``end`` (False: the cap ended it)."""

    gait_start: float
    end: float
    settled: bool

    @property
    def duration(self) -> float:
        return self.end - self.gait_start

    @classmethod
    def of(cls, log: RunLog, gait_start: float, *, cap: float, end: float | None = None,
           stubs: list[int] | None = None) -> "StartUp":
        """The start-up of a run whose gait started at ``gait_start`` (s): until the touchdown that begins SETTLE_HOPS
        clean hops in a row, by ``gait_start + cap`` at the latest (and by ``end``, s, the gait's stop, and the log's
        end). A clean hop is a stance of at most SETTLE_STANCE times Eq. 20's stance time and the flight after it,
        with no toe stub and no fall (body tilted past FLIP_PITCH or on the floor) in either. ``stubs``: the run's
        :func:`toe_stubs`, if already found."""
        p = log.robot.params
        longest = SETTLE_STANCE * slip.stance_time(p.total_mass, p.total_stiffness)
        limit = min(gait_start + cap, log.duration, math.inf if end is None else end)
        last = log.n if end is None else int(round(end / log.period))
        stances = [(a, b) for a, b in Hops.of(log, gait_start).stance if b <= last]
        bad = (_tilt(log) > FLIP_PITCH) | (log.body_clearance()[: log.n] <= 0.0)
        bad[toe_stubs(log) if stubs is None else stubs] = True
        events_before = np.r_[0, np.cumsum(bad)]          # events_before[k]: rows with an event before row k
        row = 0
        for i, (a, b) in enumerate(stances):
            hop_end = stances[i + 1][0] if i + 1 < len(stances) else b
            clean = (b - a) * log.period <= longest and events_before[hop_end] == events_before[a]
            row = row + 1 if clean else 0
            if row == SETTLE_HOPS:
                t = stances[i - SETTLE_HOPS + 1][0] * log.period
                if t <= limit:
                    return cls(gait_start, t, True)
                break
        return cls(gait_start, limit, False)


FLIP_WHY = f"flip: body tilted past {math.degrees(FLIP_PITCH):.0f} deg"
STRIKE_WHY = "the body hit the floor"
STUB_WHY = f"toe stub: a retracting toe hit the floor and cost over {STUB_SPEED_LOSS:g} m/s of forward speed"


def _tilt(log: RunLog) -> np.ndarray:
    """The body's tilt (rad): |pitch|, and |roll| where larger on the 3D model."""
    pose = log.body_pose()
    tilt = np.abs(pose["pitch_rad"])
    return np.maximum(tilt, np.abs(pose["roll_rad"])) if not log.robot.kind.planar else tilt


def failure(log: RunLog, after: float = 0.0, stubs_after: float | None = None,
            stubs: list[int] | None = None) -> tuple[float, str] | None:
    """When (s) and why a pronking run failed (flip, body strike, toe stub, divergence), or None.
    The first failure at or after ``after`` (s) wins; toe stubs count only from ``stubs_after``
    (default: ``after``). ``stubs``: the run's :func:`toe_stubs`, if already found."""
    k_after = int(round(after / log.period))
    k_stubs = k_after if stubs_after is None else int(round(stubs_after / log.period))
    events = []
    tilt = _tilt(log)
    tilt[:k_after] = 0.0
    flipped = np.flatnonzero(tilt > FLIP_PITCH)
    if flipped.size:
        events.append((flipped[0], FLIP_WHY))
    struck = np.flatnonzero(log.body_clearance()[k_after:] <= 0.0) + k_after
    if struck.size:
        events.append((struck[0], STRIKE_WHY))
    later = [k for k in (toe_stubs(log) if stubs is None else stubs) if k >= k_stubs]
    if later:
        events.append((later[0], STUB_WHY))
    if not log.complete:
        cause = log.failure.cause
        events.append((int(round(log.failure.time / log.period)),
                       f"diverged ({cause})" if isinstance(log.failure, SimulationDiverged) else cause))
    if not events:
        return None
    k, why = min(events)
    return k * log.period, why


def toe_stubs(log: RunLog, start: int = 0) -> list[int]:
    """Log rows where a toe stub begins, at or after row ``start``, in time order (module docstring). A toe
    chattering on the floor touches it many times in one stub: touches less than MIN_FLIGHT after the
    previous one are the same stub."""
    rob = log.robot
    vx = log.body_pose()["vx_mps"]
    hip_speed = log.leg_hip_speed
    contact = log.contact()
    flicker = int(round(MIN_FLIGHT / log.period))
    touches = []
    for j in range(rob.n_legs):
        for a, b in intervals(contact[:, j]):
            if a < start or hip_speed[a:b, j].min() >= SWING_SPEED:
                continue
            after = min(b + flicker, log.n)
            if vx[a] - vx[a:after].min() > STUB_SPEED_LOSS:
                touches.append(a)
    stubs: list[int] = []
    last = -flicker
    for a in sorted(touches):
        if a - last >= flicker:
            stubs.append(a)
        last = a
    return stubs


def startup_events(log: RunLog, startup: StartUp, stubs: list[int] | None = None) -> list[dict]:
    """The start-up's events, in time order: every toe stub, fall (flip or body strike begins) and missed
    touchdown (:mod:`rhex.experiments.touchdown_eval`) before ``startup.end``, from the run's start (standing
    included), each ``{"time_s", "event", "what"}``. ``stubs``: the run's :func:`toe_stubs`, if already found."""
    from rhex.experiments.touchdown_eval import MISS_WINDOW, missed_touchdowns   # it imports this module

    k_end = int(round(startup.end / log.period))
    found = [(k, "toe stub", STUB_WHY) for k in (toe_stubs(log) if stubs is None else stubs) if k < k_end]
    gap = int(round(FALL_GAP / log.period))
    found += [(a, "fall", FLIP_WHY) for a, _ in merge_gaps(_tilt(log)[:k_end] > FLIP_PITCH, gap)]
    found += [(a, "fall", STRIKE_WHY) for a, _ in merge_gaps(log.body_clearance()[:k_end] <= 0.0, gap)]
    found += [(k, "missed touchdown", "a leg group landed and its detector did not fire within "
               f"{MISS_WINDOW * 1e3:g} ms") for k in missed_touchdowns(log, end=startup.end)]
    return [{"time_s": k * log.period, "event": event, "what": what} for k, event, what in sorted(found)]


def startup_summary(log: RunLog, startup: StartUp, stubs: list[int] | None = None) -> dict:
    """The ``startup`` section of a pronking summary: when it began and ended, whether its hops settled, its
    events (:func:`startup_events`) and how many of each."""
    events = startup_events(log, startup, stubs)
    kinds = [e["event"] for e in events]
    return {"gait_start_s": startup.gait_start, "end_s": startup.end, "duration_s": startup.duration,
            "settled": startup.settled, "events": events, "toe_stubs": kinds.count("toe stub"),
            "falls": kinds.count("fall"), "missed_touchdowns": kinds.count("missed touchdown")}


def describe_failure(found: tuple[float, str] | None) -> str:
    return "" if found is None else f"{found[1]} at t = {found[0]:.3f} s"


NO_HOPS = f"no hops: the robot never left the floor with all its toes (for {MIN_FLIGHT * 1e3:g} ms or more) in the window"


def gait_summary(log: RunLog, *, start: float | None = None, end: float | None = None,
                 startup: StartUp | None = None) -> dict:
    """Speed, power, ε, stance/flight times, pitch and clearance from ``start`` to ``end`` (s; default: the end).

    With ``startup`` (a pronking run's :class:`StartUp`), ``start`` defaults to its end, the summary has a
    ``startup`` section (:func:`startup_summary`), and ``failure`` and ``toe_stubs`` are the steady gait's (from
    the start-up's end: :func:`steady_failure`, or no hops at all in the window; toe stubs only up to ``end``, the
    gait's stop, after which the legs swing back to standing); without, ``start`` defaults to 1 s and they are
    the whole run's. Hop statistics of a window without hops are NaN (null in JSON, - in tables), and a
    ``note`` says so."""
    p = log.robot.params
    start = (1.0 if startup is None else startup.end) if start is None else start
    k0 = int(round(start / log.period))
    n = log.n if end is None else min(log.n, int(round(end / log.period)))
    pose = log.body_pose()
    hops = Hops.of(log, start)
    hops = Hops([h for h in hops.stance if h[1] <= n], [h for h in hops.flight if h[1] <= n])
    duration = (n - 1 - k0) * log.period
    stubs = toe_stubs(log)
    steady_stubs = stubs if startup is None else [k for k in stubs if round(startup.end / log.period) <= k < n]
    speed = log.travelled(k0, n) / duration if duration > 0 else float("nan")
    power = float(log.power[k0:n].mean()) if n > k0 else float("nan")
    stance, flight = hops.stance_times(log.period), hops.flight_times(log.period)
    lowest_toe = log.toe_clearance().min(axis=1)
    clearance = [float(lowest_toe[a:b].max()) for a, b in hops.flight]
    return {
        "window_s": duration,
        "hops": len(hops.stance),
        "speed_mps": speed,
        "power_w": power,
        "specific_resistance": specific_resistance(power, speed, p.total_mass, p.sim.gravity),
        "stance_time_ms": mean_std(stance * 1e3),
        "flight_time_ms": mean_std(flight * 1e3),
        "ground_clearance_m": mean_std(clearance),
        "retraction_clearance": retraction_clearance(log, k0, n),
        "pitch_deg": value_range(np.degrees(pose["pitch_rad"][k0:n])),
        **(_lateral(pose, k0, n, duration) if not log.robot.kind.planar else {}),
        **({} if hops.stance else {"note": NO_HOPS}),
        **({} if startup is None else {"startup": startup_summary(log, startup, stubs)}),
        "failure": (describe_failure(failure(log, stubs=stubs)) if startup is None
                    else steady_failure(log, startup, steady_stubs) or ("" if hops.stance else NO_HOPS)),
        "toe_stubs": len(steady_stubs),                      # as the failure: the whole run's, or after the start-up
    }


def retraction_clearance(log: RunLog, start: int = 0, stop: int | None = None) -> dict:
    """Per leg position (front, middle, rear: the 3D model's left and right legs pooled), over rows ``start`` to
    ``stop`` (module docstring): ``passes``, how often a toe passed under its hip swinging forward (the hip angle
    falling through zero), ``under_hip_m``, its median clearance there, ``ground_m``, the ground a toe passed over
    (per leg: its horizontal path, about the distance travelled, more where it slid), and ``below_1cm`` and
    ``below_2cm``, the fractions of that ground it passed lower than LOW_TRACK's heights (on it, in stance or
    dragging, counts as 0); and how the clearance under the hip follows the body's pitch there (+ nose down):
    ``pitch_deg``, its median at the passes, ``pitch_correlation``, the clearance's correlation with it, and
    ``clearance_per_deg_m``, the clearance's least-squares slope on it (m per degree); NaN where there are none
    (for the last two, fewer than three passes)."""
    stop = log.n if stop is None else min(stop, log.n)
    gap = np.maximum(log.toe_clearance()[start:stop], 0.0)
    angle = log.leg_hip_angle[start:stop]
    pitch = np.degrees(log.body_pose()["pitch_rad"][start:stop][1:])
    toes = log.toe_positions()[start:stop, :, :1 if log.robot.kind.planar else 2]
    step = np.linalg.norm(np.diff(toes, axis=0), axis=2)          # (rows - 1, legs) m
    height = 0.5 * (gap[1:] + gap[:-1])
    passing = (angle[:-1] > 0.0) & (angle[1:] <= 0.0)             # under the hip, swinging forward
    names = [name.split("_")[-1] for name in log.robot.kind.leg_names]
    out = {}
    for position in dict.fromkeys(names):
        legs = [j for j, name in enumerate(names) if name == position]
        under = np.concatenate([gap[1:, j][passing[:, j]] for j in legs])
        at = np.concatenate([pitch[passing[:, j]] for j in legs])
        ground = float(step[:, legs].sum())
        low = [float(step[:, legs][height[:, legs] < h].sum()) / ground if ground > 0.0 else float("nan")
               for h in LOW_TRACK]
        spread = under.size >= 3 and np.ptp(at) > 0.0 and np.ptp(under) > 0.0
        out[position] = {"passes": int(under.size), "under_hip_m": float(np.median(under)) if under.size else
                         float("nan"), "ground_m": ground / len(legs),
                         **{f"below_{h * 100:g}cm": f for h, f in zip(LOW_TRACK, low)},
                         "pitch_deg": float(np.median(at)) if at.size else float("nan"),
                         "pitch_correlation": float(np.corrcoef(at, under)[0, 1]) if spread else float("nan"),
                         "clearance_per_deg_m": float(np.polyfit(at, under, 1)[0]) if spread else float("nan")}
    return out


def steady_failure(log: RunLog, startup: StartUp, stubs: list[int] | None = None) -> str:
    """The steady gait's failure (:func:`failure` from the start-up's end), described; "" for none. A fall that
    began in the start-up and still holds at its end is said to be one."""
    found = failure(log, after=startup.end, stubs=stubs)
    k = int(round(startup.end / log.period))
    if found is not None and found[1] in (FLIP_WHY, STRIKE_WHY) and round(found[0] / log.period) == k > 0:
        down = _tilt(log)[k - 1] > FLIP_PITCH if found[1] == FLIP_WHY else log.body_clearance()[k - 1] <= 0.0
        if down:
            return f"{found[1]} in the start-up and was still down at its end, t = {found[0]:.3f} s"
    return describe_failure(found)


def _lateral(pose: dict, k0: int, n: int, duration: float) -> dict:
    """3D only: roll range, yaw drift and sideways drift over the window."""
    yaw = np.unwrap(pose["yaw_rad"][k0:n])
    return {"roll_deg": value_range(np.degrees(pose["roll_rad"][k0:n])),
            "yaw_drift_deg_per_s": float(np.degrees(yaw[-1] - yaw[0]) / duration) if n > k0 else float("nan"),
            "lateral_drift_m": float(pose["y_m"][n - 1] - pose["y_m"][k0]) if n > k0 else float("nan")}


def value_range(values: np.ndarray) -> dict:
    """``{"min", "max", "range"}`` of the values; NaN for none."""
    if values.size == 0:
        return {"min": float("nan"), "max": float("nan"), "range": float("nan")}
    return {"min": float(values.min()), "max": float(values.max()), "range": float(np.ptp(values))}


def specific_resistance(power: float, speed: float, mass: float, gravity: float) -> float:
    """ε = P / (m g v) (§4.8); NaN when the robot does not move forward."""
    return power / (mass * gravity * speed) if speed > 0 else float("nan")


