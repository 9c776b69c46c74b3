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
reported as ``startup_failure``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rhex.control.interface import Controller
from rhex.control.pronk import TABLE7_BACK, TABLE7_FRONT, GaitParams, PronkController
from rhex.experiments.gait import Hops, crossing_time, describe_failure, failure, specific_resistance, toe_stubs
from rhex.experiments.statistics import mean_std
from rhex.model import slip
from rhex.params import RobotParams
from rhex.sensing.gyro import GyroSpec
from rhex.simulation import InitialState, RunLog, Simulation

TABLE6 = {"speed_mps": 0.97, "power_w": 140.0, "specific_resistance": 1.85, "runs": 25, "successes": 20}  # §4.6


@dataclass(frozen=True)
class TrialSettings:
    runs: int = 25
    run_up: float = 2.0                       # m before the first line
    distance: float = 2.0                     # m between the lines (§4.6)
    timeout: float = 20.0                     # s
    pitch_spread: float = math.radians(1.0)   # rad, uniform +-
    leg_spread: float = math.radians(1.0)     # rad, uniform +- per model leg
    start_delay: float = 0.2                  # s
    start_spread: float = 0.05                # s, uniform +-
    seed: int = 0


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


def timed_run(params: RobotParams, index: int, settings: TrialSettings,
              make_controller: Callable[[RobotParams, float], Controller], *, kind: str = "sagittal",
              gyro: GyroSpec | None = None) -> TimedRun:
    """One timed run of the controller ``make_controller(params, start_time)`` (module docstring)."""
    rng = np.random.default_rng([settings.seed, index])
    sim = Simulation(params, kind, seed=settings.seed * 1000 + index, gyro=gyro)
    n_legs = sim.robot.n_legs
    start = settings.start_delay + rng.uniform(-1, 1) * settings.start_spread
    initial = InitialState(hip_angles=tuple(rng.uniform(-1, 1, n_legs) * settings.leg_spread),
                           pitch=float(rng.uniform(-1, 1) * settings.pitch_spread))
    finish = settings.run_up + settings.distance
    x_adr = 0

    def past_finish(data, t: float) -> bool:
        return data.qpos[x_adr] > finish + 0.05

    controller = make_controller(params, start)
    log = sim.run(controller, settings.timeout, initial=initial, stop=past_finish)
    x = log.body_pose()["x_m"]
    t1 = line_crossing(log.time, x, settings.run_up)
    t2 = line_crossing(log.time, x, finish)
    stubs = toe_stubs(log)
    found = failure(log, stubs=stubs)
    startup = ""
    if found is not None and found[1].startswith("toe stub") and (t1 is None or found[0] < t1):
        # a stub in the run-up is reported apart; flips and strikes count from the start, stubs from line 1
        startup = describe_failure(found)
        found = failure(log, stubs_after=t1 if t1 is not None else log.duration, stubs=stubs)
    if found is not None and t2 is not None and found[0] > t2:
        found = None                           # after the finish line: not part of the trial
    why = describe_failure(found)
    if not why and t2 is None:
        why = f"stall: did not reach the second line within {settings.timeout:g} s"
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
        })
    return TimedRun(row, log, controller, window)


def speed_trial(params: RobotParams, index: int, settings: TrialSettings, *, kind: str = "sagittal",
                front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK) -> tuple[dict, RunLog]:
    """One timed run of the pronking controller; returns its Table 6 row and its log."""
    run = timed_run(params, index, settings, lambda p, start: PronkController(p, front, back, start_time=start),
                    kind=kind)
    return run.row, run.log


def speed_trials(params: RobotParams, settings: TrialSettings = TrialSettings(), *, kind: str = "sagittal",
                 front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK,
                 progress: Callable[[int], None] | None = None) -> dict:
    """All runs, the statistics over the successful ones, and the SLIP model's predictions beside them."""
    rows = []
    for i in range(settings.runs):
        row, _ = speed_trial(params, i, settings, kind=kind, front=front, back=back)
        rows.append(row)
        if progress is not None:
            progress(i + 1)
    good = [r for r in rows if r["success"]]

    timed = [r for r in rows if "elapsed_s" in r]

    def stats(key: str, among: list[dict] | None = None) -> dict:
        return mean_std(r[key] for r in (good if among is None else among) if key in r)

    result = {"runs": len(rows), "successes": len(good), "speed_mps": stats("speed_mps"), "power_w": stats("power_w"),
              "specific_resistance": stats("specific_resistance"), "stance_time_ms": stats("stance_time_ms"),
              "flight_time_ms": stats("flight_time_ms"), "apex_height_m": stats("apex_height_m"),
              "ground_clearance_m": stats("ground_clearance_m"),
              # the same over every run that reached the second line, successful or not
              "all_timed_runs": {"runs": len(timed), "speed_mps": stats("speed_mps", timed),
                                 "power_w": stats("power_w", timed),
                                 "specific_resistance": stats("specific_resistance", timed)}}
    result["slip_model"] = slip_comparison(params, result, front)
    result["thesis_table6"] = TABLE6
    result["trials"] = rows
    result["settings"] = {"runs": settings.runs, "run_up_m": settings.run_up, "distance_m": settings.distance,
                          "timeout_s": settings.timeout, "pitch_spread_deg": math.degrees(settings.pitch_spread),
                          "leg_spread_deg": math.degrees(settings.leg_spread), "start_delay_s": settings.start_delay,
                          "start_spread_s": settings.start_spread, "seed": settings.seed, "model": kind}
    return result


def slip_comparison(params: RobotParams, result: dict, front: GaitParams) -> dict:
    """The SLIP model's stance time (Eq. 20), flight time (Eq. 23, from the measured apex), touchdown
    angle for the measured speed (Eq. 21) and top speed at 25 deg (Eq. 22), beside the measurements."""
    stance = slip.stance_time(params.total_mass, params.total_stiffness)
    speed, apex = result["speed_mps"]["mean"], result["apex_height_m"]["mean"]
    out = {"stance_time_ms": {"model": stance * 1e3, "measured": result["stance_time_ms"]["mean"]},
           "top_speed_mps": {"model": slip.top_speed(math.radians(25), stance, params.leg.length), "measured": speed}}
    if math.isfinite(apex) and apex >= 0:
        out["flight_time_ms"] = {"model": slip.flight_time(apex, params.sim.gravity) * 1e3,
                                 "measured": result["flight_time_ms"]["mean"]}
    if math.isfinite(speed):
        try:
            angle = math.degrees(slip.touchdown_angle(speed, stance, params.leg.length))
        except ValueError:
            angle = float("nan")
        out["touchdown_angle_deg"] = {"model": angle, "commanded_front": math.degrees(front.touchdown_angle)}
    return out
