"""The stance-time drop test (§4.6 "Model Validation", Table 8).

The robot is dropped flat from a small height with its legs held at a fixed
angle; the stance time runs from the first toe touching the floor to the last
toe leaving it (the thesis read both from 1000 frame/s video). Each drop
varies the height and pitch a little (seeded). The drop height matters:
gravity lengthens the stance and damping shortens it, which Eq. 20 leaves out;
for radial legs with Table 9's damping per leg, the damped spring-mass with
gravity gives 96 ms from 5 cm and 82 ms from 40 cm,
so Table 8's 82-94 ms spread is what a hand-held drop's height spread gives.
The default, 25 +- 5 cm, is a short drop whose gravity correction is small.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rhex.control import Controller, HoldPosture
from rhex.control.pronk import FRONT, TABLE7_BACK, TABLE7_FRONT, PronkController
from rhex.errors import ExperimentFailed
from rhex.experiments.gait import crossing_time
from rhex.experiments.statistics import mean_std
from rhex.model.robot import END_STOP_MARGIN
from rhex.model import slip
from rhex.params import RobotParams
from rhex.simulation import InitialState, RunLog, Simulation

TABLE8_STANCE_MS = (83, 94, 82, 84, 88, 86, 84, 83, 83, 84)  # Table 8, stance time per trial (ms)


@dataclass(frozen=True)
class DropSettings:
    drops: int = 10
    height: float = 0.25            # m, toes' lowest point above the floor at release
    height_spread: float = 0.05     # m, uniform +- spread between drops
    pitch_spread: float = math.radians(0.5)  # rad, uniform +- spread of the release pitch
    leg_angle: float = 0.0          # rad, hips held here (0 = straight down)
    seed: int = 0


@dataclass(frozen=True)
class Drop:
    height: float        # m
    pitch: float         # rad
    touchdown: float     # s after release
    liftoff: float       # s after release

    @property
    def stance_time(self) -> float:
        return self.liftoff - self.touchdown


def crossing_times(time: np.ndarray, clearance: np.ndarray) -> tuple[float, float]:
    """First touchdown and the following liftoff of any toe (s), interpolated between samples.

    ``clearance`` is (n, legs), the toes' height above the floor; in contact when <= 0."""
    lowest = clearance.min(axis=1)
    down = np.flatnonzero(lowest <= 0.0)
    if down.size == 0:
        raise ExperimentFailed("drop test: no toe touched the floor")
    i = int(down[0])
    up = np.flatnonzero(lowest[i:] > 0.0)
    if up.size == 0:
        raise ExperimentFailed("drop test: the toes never left the floor (no bounce to time)")
    return crossing_time(time, lowest, i), crossing_time(time, lowest, i + int(up[0]))


def release_height(params: RobotParams, hip_angles: np.ndarray | float, height: float, pitch: float = 0.0) -> float:
    """Body centre height (m) that puts the lowest toe sphere ``height`` above the floor, with the body
    pitched by ``pitch`` (rad; its lower end drops by half the body length times |sin pitch|) and the unloaded
    springs resting on their extension stops (``END_STOP_MARGIN`` along the spring's axis)."""
    reach = params.leg.length - params.leg.toe_radius
    rest = END_STOP_MARGIN * math.cos(params.leg.compliance_angle)
    lowest = float(np.max(reach * np.cos(np.asarray(hip_angles, dtype=float)))) - rest + params.leg.toe_radius
    return height + lowest + (params.body.length / 2) * abs(math.sin(pitch))


def pronk_touchdown_angles(robot) -> tuple[float, ...]:
    """Each model leg's hip angle at the Table 7 touchdown angles (rad; toes ahead are negative)."""
    motor_angles = np.where(FRONT, -TABLE7_FRONT.touchdown_angle, -TABLE7_BACK.touchdown_angle)
    return tuple(float(motor_angles[list(robot.motor_to_joint).index(j)]) for j in range(robot.n_legs))


def drop_log(sim: Simulation, controller: Controller, *, height: float, leg_angle: float | tuple[float, ...],
             pitch: float = 0.0, forward_speed: float = 0.0, vertical_speed: float = 0.0, linger: float = 0.05,
             max_stance: float = 0.4) -> RunLog:
    """Release the robot with its springs unloaded, the lowest toe ``height`` m above the floor, hips at
    ``leg_angle`` (rad, one or per model leg) and the given velocity (m/s, vertical <= 0); the run stops
    ``linger`` s after the toes last left the floor, or ``max_stance`` s after the fall."""
    p = sim.params
    toe_geoms, r = sim.robot.toe_geoms, p.leg.toe_radius
    state = {"landed": False, "left": None}

    def stop(data, t: float) -> bool:
        touching = bool(np.any(data.geom_xpos[toe_geoms, 2] - r <= 0.0))
        state["landed"] |= touching
        if touching:
            state["left"] = None
        elif state["landed"] and state["left"] is None:
            state["left"] = t
        return state["left"] is not None and t > state["left"] + linger

    g, down = p.sim.gravity, -vertical_speed
    fall_time = (math.sqrt(down ** 2 + 2 * g * height) - down) / g
    log = sim.run(controller, fall_time + max_stance, stop=stop,
                  initial=InitialState(hip_angles=leg_angle, height=release_height(p, leg_angle, height, pitch),
                                       pitch=pitch, forward_speed=forward_speed, vertical_speed=vertical_speed))
    if not log.complete:
        raise log.failure
    return log


def run_drop(sim: Simulation, controller: Controller, *, height: float, pitch: float,
             leg_angle: float | tuple[float, ...]) -> tuple[Drop, RunLog]:
    """One drop from rest (see :func:`drop_log`), timed from the toes' contact."""
    log = drop_log(sim, controller, height=height, leg_angle=leg_angle, pitch=pitch)
    touchdown, liftoff = crossing_times(log.time, log.toe_clearance())
    return Drop(height, pitch, touchdown, liftoff), log


def drop_test(params: RobotParams, settings: DropSettings = DropSettings(), *, kind: str = "sagittal",
              controller: str = "hold", progress: Callable[[int], None] | None = None) -> dict:
    """Run the drops and compare their stance time with Eq. 20, the damped model (radial legs) and Table 8.

    ``controller``: "hold" keeps the hips at ``settings.leg_angle``; "pronk" drops the robot with the
    pronking controller in flight, legs at the Table 7 touchdown angles, so the stance is its
    detected touchdown and two-speed protraction (§4.5)."""
    rng = np.random.default_rng(settings.seed)
    sim = Simulation(params, kind, seed=settings.seed)
    if controller == "pronk":
        leg_angle = pronk_touchdown_angles(sim.robot)

        def factory() -> Controller:
            return PronkController(params, airborne=True)
    elif controller == "hold":
        leg_angle = settings.leg_angle

        def factory() -> Controller:
            return HoldPosture(settings.leg_angle)
    else:
        raise ValueError(f"controller must be 'hold' or 'pronk', got {controller!r}")
    drops = []
    for i in range(settings.drops):
        height = settings.height + rng.uniform(-1, 1) * settings.height_spread
        pitch = rng.uniform(-1, 1) * settings.pitch_spread
        drop, _ = run_drop(sim, factory(), height=height, pitch=pitch, leg_angle=leg_angle)
        drops.append(drop)
        if progress is not None:
            progress(i + 1)
    stance_ms = np.array([d.stance_time * 1e3 for d in drops])
    k_total = params.total_stiffness
    radial = params.leg.compliance_angle == 0.0        # the damped spring-mass describes a radial leg only
    damped = [slip.drop_stance_time(params.sprung_mass, k_total, 6 * params.leg.damping, params.sim.gravity, d.height) * 1e3
              if radial else None for d in drops]
    return {
        "drops": [{"drop": i + 1, "height_m": d.height, "pitch_deg": math.degrees(d.pitch),
                   "touchdown_ms": d.touchdown * 1e3, "liftoff_ms": d.liftoff * 1e3,
                   "stance_time_ms": d.stance_time * 1e3, "damped_model_ms": m}
                  for i, (d, m) in enumerate(zip(drops, damped))],
        "stance_time_ms": {**{k: v for k, v in mean_std(stance_ms).items() if k != "n"}, "per_drop": stance_ms.tolist()},
        "eq20_ms": slip.stance_time(params.total_mass, k_total) * 1e3,
        "damped_model_ms": {"mean": float(np.mean(damped)) if radial else None},
        "table8_ms": {**mean_std(TABLE8_STANCE_MS), "min": min(TABLE8_STANCE_MS), "max": max(TABLE8_STANCE_MS)},
        "settings": {"drops": settings.drops, "height_m": settings.height, "height_spread_m": settings.height_spread,
                     "pitch_spread_deg": math.degrees(settings.pitch_spread),
                     "leg_angle_deg": np.degrees(leg_angle).tolist(), "seed": settings.seed, "model": kind,
                     "controller": controller},
    }
