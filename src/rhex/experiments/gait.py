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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rhex.experiments.statistics import mean_std
from rhex.simulation import RunLog

# Chosen thresholds (the thesis judged its trials by eye, §4.6):
FLIP_PITCH = math.radians(45.0)      # beyond this the robot has flipped or nose-dived (pronking pitch stays within ~10 deg)
MIN_FLIGHT = 0.015                   # s: shorter airborne gaps are contact flicker (a toe bouncing or dragging)
SWING_SPEED = -2.0                   # rad/s: a leg turning back this fast is retracting (stance sweeps forwards)
STUB_SPEED_LOSS = 0.15               # m/s lost during a retracting toe's contact: a stub (dragging costs ~0.05, stubs 0.5)


def intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the runs of True in a boolean series (stop exclusive)."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def crossing_time(time: np.ndarray, values: np.ndarray, k: int, level: float = 0.0) -> float:
    """The instant (s) ``values`` crosses ``level`` between rows k-1 and k, interpolated linearly
    (``time[0]`` if k is 0)."""
    if k == 0:
        return float(time[0])
    a, b = values[k - 1], values[k]
    return float(time[k - 1] + (time[k] - time[k - 1]) * (level - a) / (b - a))


def merge_gaps(mask: np.ndarray, min_gap: int) -> list[tuple[int, int]]:
    """(start, stop) runs of True with the gaps between them shorter than ``min_gap`` rows merged
    (contact flicker, a toe chattering on the floor)."""
    merged: list[tuple[int, int]] = []
    for a, b in intervals(mask):
        if merged and a - merged[-1][1] < min_gap:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return merged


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


def failure(log: RunLog, after: float = 0.0, stubs_after: float | None = None,
            stubs: list[int] | None = None) -> tuple[float, str] | None:
    """When (s) and why a pronking run failed (flip, body strike, toe stub, divergence), or None.
    The first failure at or after ``after`` (s) wins; toe stubs count only from ``stubs_after``
    (default: ``after``). ``stubs``: the run's :func:`toe_stubs`, if already found."""
    n = log.n
    k_after = int(round(after / log.period))
    k_stubs = k_after if stubs_after is None else int(round(stubs_after / log.period))
    pose = log.body_pose()
    events = []
    tilt = np.abs(pose["pitch_rad"])
    if log.robot.kind == "3d":
        tilt = np.maximum(tilt, np.abs(pose["roll_rad"]))
    tilt[:k_after] = 0.0
    flipped = np.flatnonzero(tilt > FLIP_PITCH)
    if flipped.size:
        events.append((flipped[0], f"flip: body tilted past {math.degrees(FLIP_PITCH):.0f} deg"))
    struck = np.flatnonzero(log.body_clearance()[k_after:] <= 0.0) + k_after
    if struck.size:
        events.append((struck[0], "the body hit the floor"))
    later = [k for k in (toe_stubs(log) if stubs is None else stubs) if k >= k_stubs]
    if later:
        events.append((later[0], "toe stub: a retracting toe hit the floor and cost over 0.15 m/s of forward speed"))
    if not log.complete:
        events.append((n - 1, str(log.failure)))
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
    hip_speed = log.qvel[: log.n][:, rob.hip_dof]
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


def describe_failure(found: tuple[float, str] | None) -> str:
    return "" if found is None else f"{found[1]} at t = {found[0]:.3f} s"


def gait_summary(log: RunLog, *, start: float = 1.0, end: float | None = None) -> dict:
    """Speed, power, ε, stance/flight times, pitch and clearance from ``start`` to ``end`` (s; default: the end)."""
    p = log.robot.params
    k0 = int(round(start / log.period))
    n = log.n if end is None else min(log.n, int(round(end / log.period)))
    pose = log.body_pose()
    hops = Hops.of(log, start)
    hops = Hops([h for h in hops.stance if h[1] <= n], [h for h in hops.flight if h[1] <= n])
    duration = (n - 1 - k0) * log.period
    stubs = toe_stubs(log)
    speed = float((pose["x_m"][n - 1] - pose["x_m"][k0]) / duration) if duration > 0 else float("nan")
    power = float(log.scalars[k0:n, 3].mean()) if n > k0 else float("nan")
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
        "pitch_deg": value_range(np.degrees(pose["pitch_rad"][k0:n])),
        **(_lateral(pose, k0, n, duration) if log.robot.kind == "3d" else {}),
        "failure": describe_failure(failure(log, stubs=stubs)),
        "toe_stubs": len(stubs),                             # over the whole run, as the failure
    }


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


