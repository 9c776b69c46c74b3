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
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import matplotlib
import mujoco
import numpy as np

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402

from rhex.control.tripod import TRIPOD_A, TripodGait, TripodWalk, WalkGains  # noqa: E402
from rhex.errors import InputError  # noqa: E402
from rhex.experiments.gait import describe_failure, failure, merge_gaps, specific_resistance, value_range  # noqa: E402
from rhex.params import RobotParams  # noqa: E402
from rhex.simulation import RunLog, Simulation  # noqa: E402
from rhex.experiments.figures import save_figure  # noqa: E402

THESIS_SPEED_MPS = 0.7            # §1.4: "maximum walking speed of approximately 0.7 m/s"
THESIS_RECIRCULATION_S = 0.2      # §1.4: "~300 degree arc (approximately 200 ms ...)"
THESIS_LEG_SPEED = 5 * 2 * math.pi   # rad/s, §1.4: "no-load maximum leg speed of 5 rev/s"
SUPPORT_CLEARANCE = 1e-3          # m, toe height up to which a loaded leg still supports (see above)
SUPPORT_COMPRESSION = 1e-3        # m, spring compression of a leg that carries load (1.9 N at 1879 N/m, Table 9)


@dataclass(frozen=True)
class WalkSettings:
    """Timing of one walk (s): start walking at ``start``, stop at ``stop`` (None: walk to the end),
    measure from ``settle`` after the clock starts."""

    duration: float = 10.0
    start: float = 0.2
    stop: float | None = None
    settle: float = 1.0
    seed: int = 0


def walk(params: RobotParams, gait: TripodGait, settings: WalkSettings = WalkSettings(), *,
         gains: WalkGains = WalkGains(), progress: Callable[[float], None] | None = None) -> tuple[dict, RunLog]:
    """One tripod walk in the 3D model; returns its summary and log."""
    controller = TripodWalk(params, gait, gains=gains, start_time=settings.start, stop_time=settings.stop)
    log = Simulation(params, "3d", seed=settings.seed).run(controller, settings.duration, progress=progress)
    return walk_summary(log, controller, settings), log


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
        "yaw_drift_deg": float(np.degrees(pose["yaw_rad"][k1 - 1] - pose["yaw_rad"][k0])),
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
        data.qpos[:] = log.qpos[k]
        mujoco.mj_kinematics(m, data)
        out[k] = mass @ data.xipos / mass.sum()
    return out


def supporting(log: RunLog) -> np.ndarray:
    """(n, n_legs) bool: the leg carries load (spring compressed at least ``SUPPORT_COMPRESSION``) on a toe
    within ``SUPPORT_CLEARANCE`` of the floor."""
    compression = log.qpos[: log.n][:, log.robot.spring_qpos]
    return (log.toe_clearance() <= SUPPORT_CLEARANCE) & (compression >= SUPPORT_COMPRESSION)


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


def walk_sweep(params: RobotParams, periods: Sequence[float], sweeps: Sequence[float], *, duty: float,
               offset: float, settings: WalkSettings = WalkSettings(duration=6.0), gains: WalkGains = WalkGains(),
               progress: Callable[[int], None] | None = None) -> dict:
    """Walk every (period, sweep) pair (s, rad) at one duty factor and offset; a pair the hips cannot turn at
    their rated speed is listed as infeasible with the reason. Returns the rows and the fastest statically
    stable walk."""
    rows = []
    for period, sweep in itertools.product(periods, sweeps):
        gait = TripodGait(period=period, duty=duty, sweep=sweep, offset=offset)
        row = {"period_s": period, "sweep_deg": round(math.degrees(sweep), 9), "duty": duty, "offset_deg": math.degrees(offset),
               "recirculation_speed_radps": gait.recirculation_speed}
        try:
            gait.check(params.motor.max_hip_speed)
        except InputError as exc:
            beyond = gait.recirculation_speed > params.motor.max_hip_speed
            row.update({"feasible": False, "note": f"recirculation {gait.recirculation_speed:.3g} rad/s above the rated "
                                                   f"{params.motor.max_hip_speed:g} rad/s" if beyond else str(exc)})
        else:
            summary, _ = walk(params, gait, replace(settings, stop=None), gains=gains)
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
        if progress is not None:
            progress(len(rows))
    stable = [r for r in rows if r.get("statically_stable") and math.isfinite(r["speed_mps"])]
    best = max(stable, key=lambda r: r["speed_mps"]) if stable else None
    p = params
    no_load = no_load_hip_speed(p)
    if best is not None:
        sweep = math.radians(best["sweep_deg"])
        best = {**best, "limit_at_rated_speed_mps": recirculation_limit(sweep, duty, p.leg.length, p.motor.max_hip_speed),
                "limit_at_no_load_speed_mps": recirculation_limit(sweep, duty, p.leg.length, no_load)}
    return {
        "rows": rows,
        "fastest_statically_stable": best,
        "criterion": "support polygon: at every instant of the measurement window at least three loaded legs "
                     f"(spring compressed >= {SUPPORT_COMPRESSION * 1e3:g} mm, toe within {SUPPORT_CLEARANCE * 1e3:g} mm "
                     "of the floor) and the whole robot's COM projected strictly inside the hull of their toes; "
                     "no failure",
        "thesis": {"speed_mps": THESIS_SPEED_MPS, "recirculation_s": THESIS_RECIRCULATION_S,
                   "recirculation_limit_60deg_5revps_mps": recirculation_limit(math.radians(60), 0.5, p.leg.length,
                                                                              THESIS_LEG_SPEED)},
        "settings": {"duty": duty, "offset_deg": math.degrees(offset), "duration_s": settings.duration,
                     "settle_s": settings.settle, "start_s": settings.start, "seed": settings.seed,
                     "rated_hip_speed_radps": p.motor.max_hip_speed, "no_load_hip_speed_radps": no_load},
    }


def speed_map(result: dict, path) -> None:
    """PNG of the sweep: measured speed over the (sweep, period) grid; grey = beyond the rated hip speed,
    'S' = statically stable, red box = the fastest statically stable walk."""
    rows = result["rows"]
    periods = sorted({r["period_s"] for r in rows})
    sweeps = sorted({r["sweep_deg"] for r in rows})
    speed = np.full((len(periods), len(sweeps)), np.nan)
    fig, ax = plt.subplots(figsize=(max(7.0, 1.1 * len(sweeps) + 3), max(4.0, 0.55 * len(periods) + 2.5)))
    for r in rows:
        i, j = periods.index(r["period_s"]), sweeps.index(r["sweep_deg"])
        if r["feasible"]:
            speed[i, j] = r["speed_mps"]
            ax.text(j, i, f"{r['speed_mps']:.2f}" + ("\nS" if r["statically_stable"] else ""), ha="center",
                    va="center", color="white", fontsize="small", fontweight="bold")
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.8")
    image = ax.imshow(speed, origin="lower", cmap=cmap, aspect="auto")
    best = result["fastest_statically_stable"]
    if best is not None:
        i, j = periods.index(best["period_s"]), sweeps.index(best["sweep_deg"])
        ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="red", linewidth=3))
    ax.set_xticks(range(len(sweeps)), [f"{s:g}" for s in sweeps])
    ax.set_yticks(range(len(periods)), [f"{p:g}" for p in periods])
    ax.set_xlabel("stance sweep (deg)")
    ax.set_ylabel("clock period (s)")
    settings = result["settings"]
    ax.set_title(f"Tripod walk speed, duty {settings['duty']:g}, offset {settings['offset_deg']:g} deg\n"
                 "S: statically stable; red box: fastest of those; grey: beyond the rated hip speed", fontsize="medium")
    fig.colorbar(image, ax=ax, label="forward speed (m/s)")
    save_figure(fig, path)
