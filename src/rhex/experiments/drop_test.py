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
from dataclasses import dataclass

import numpy as np

from rhex.control import Controller, HoldPosture
from rhex.control.legs import FRONT_FOUR
from rhex.control.pronk import TABLE7_BACK, TABLE7_FRONT, PronkController
from rhex.errors import ExperimentFailed, InputError, SimulationDiverged
from rhex.experiments.contract import Experiment, Progress, Result, level_floor_only, register
from rhex.experiments.gait import crossing_time
from rhex.experiments.statistics import mean_std
from rhex.model.robot import END_STOP_MARGIN
from rhex.model import MODEL_KINDS, ModelKind, model_kind, slip
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BATCH, BodyState, InitialState, Run, RunLog, Simulation, run_batch

TABLE8_STANCE_MS = (83, 94, 82, 84, 88, 86, 84, 83, 83, 84)  # Table 8, stance time per trial (ms)


@dataclass(frozen=True)
class DropSettings(Settings):
    """The drops: how many, from how high, and what holds the legs."""

    drops: int = setting(10, "", "number of drops (Table 8: 10)", low=1, low_open=False, high=1000)
    height: float = setting(0.25, "m", "release height of the toes' lowest point above the floor", edge="cm",
                            low=0.01, low_open=False, high=1.0)
    height_spread: float = setting(0.05, "m", "uniform +- variation of the height between drops (chosen: a hand-held "
                                   "drop)", edge="cm", low=0.0, low_open=False)
    pitch_spread: float = setting(math.radians(0.5), "rad", "uniform +- spread of the release pitch (chosen)",
                                  edge="deg", low=0.0, low_open=False, high=math.radians(10), cli=False)
    leg_angle: float | None = setting(None, "rad", "hip angle held, 0 = straight down (default 0; --controller hold only)",
                                      edge="deg", low=-math.radians(30), low_open=False, high=math.radians(30),
                                      optional=True)
    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    controller: str = setting("hold", "", "hold: hips held at --leg-angle (Table 8); pronk: the pronking controller "
                              "lands and protracts (legs at the Table 7 touchdown angles)", choices=("hold", "pronk"))

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        level_floor_only(params, "the robot drops where it stands, on the level ground every terrain keeps there")

    def check(self, name: Namer) -> None:
        if self.height_spread >= self.height:
            raise InputError(f"{name.of('height_spread')} = {name.show('height_spread', self.height_spread)} is out of "
                             f"range; allowed: 0 to below {name.of('height')}")
        if self.leg_angle is not None and self.controller != "hold":
            raise InputError(f"{name.of('leg_angle')} is for {name.of('controller')} hold; the pronking controller "
                             "lands at the Table 7 touchdown angles")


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


def pronk_touchdown_angles(kind: ModelKind) -> tuple[float, ...]:
    """Each model leg's hip angle at the Table 7 touchdown angles (rad; toes ahead are negative)."""
    motor_angles = np.where(FRONT_FOUR, -TABLE7_FRONT.touchdown_angle, -TABLE7_BACK.touchdown_angle)
    return tuple(float(motor_angles[list(kind.motor_to_joint).index(j)]) for j in range(kind.n_legs))


def drop_run(params: RobotParams, controller: Controller, *, height: float, leg_angle: float | tuple[float, ...],
             pitch: float = 0.0, forward_speed: float = 0.0, vertical_speed: float = 0.0, linger: float = 0.05,
             max_stance: float = 0.4, seed: int = 0) -> Run:
    """A drop: the robot released with its springs unloaded, the lowest toe ``height`` m above the floor, hips
    at ``leg_angle`` (rad, one or per model leg) and the given velocity (m/s, vertical <= 0); the run stops
    ``linger`` s after the toes last left the floor, or ``max_stance`` s after the fall."""
    state = {"landed": False, "left": None}

    def stop(body: BodyState, t: float) -> bool:
        touching = bool(np.any(body.toe_clearance <= 0.0))
        state["landed"] |= touching
        if touching:
            state["left"] = None
        elif state["landed"] and state["left"] is None:
            state["left"] = t
        return state["left"] is not None and t > state["left"] + linger

    g, down = params.sim.gravity, -vertical_speed
    fall_time = (math.sqrt(down ** 2 + 2 * g * height) - down) / g
    return Run(controller, fall_time + max_stance, stop=stop, seed=seed,
               initial=InitialState(hip_angles=leg_angle, height=release_height(params, leg_angle, height, pitch),
                                    pitch=pitch, forward_speed=forward_speed, vertical_speed=vertical_speed))


def drop_log(sim: Simulation, controller: Controller, **drop) -> RunLog:
    """One drop (:func:`drop_run`'s keywords) on ``sim``; a divergence raises."""
    run = drop_run(sim.params, controller, seed=sim.seed, **drop)
    return landed(sim.run(run.controller, run.duration, initial=run.initial, stop=run.stop))


def landed(log: RunLog, which: str = "") -> RunLog:
    """A drop's log, which must be complete: its divergence raises, saying ``which`` drop it was."""
    if isinstance(log.failure, SimulationDiverged) and which:
        raise SimulationDiverged(log.failure.time, f"{log.failure.cause} ({which})")
    if not log.complete:
        raise log.failure
    return log


def timed_drop(log: RunLog, height: float, pitch: float) -> Drop:
    """A drop's stance, timed from the toes' contact."""
    touchdown, liftoff = crossing_times(log.time, log.toe_clearance())
    return Drop(height, pitch, touchdown, liftoff)


def run_drop(sim: Simulation, controller: Controller, *, height: float, pitch: float,
             leg_angle: float | tuple[float, ...]) -> tuple[Drop, RunLog]:
    """One drop from rest (see :func:`drop_run`), timed from the toes' contact."""
    log = drop_log(sim, controller, height=height, leg_angle=leg_angle, pitch=pitch)
    return timed_drop(log, height, pitch), log


def drop_test(params: RobotParams, settings: DropSettings = DropSettings(), *, seed: int = 0,
              progress: Progress | None = None, workers: int = 1) -> DropResult:
    """Run the drops and compare their stance time with Eq. 20, the damped model (radial legs) and Table 8.

    ``settings.controller``: "hold" keeps the hips at ``settings.leg_angle``; "pronk" drops the robot with
    the pronking controller in flight, legs at the Table 7 touchdown angles, so the stance is its
    detected touchdown and two-speed protraction (§4.5)."""
    rng = np.random.default_rng(seed)
    if settings.controller == "pronk":
        leg_angle = pronk_touchdown_angles(model_kind(settings.model))

        def factory() -> Controller:
            return PronkController(params, airborne=True)
    else:
        leg_angle = settings.leg_angle or 0.0

        def factory() -> Controller:
            return HoldPosture(leg_angle)
    starts = []
    for _ in range(settings.drops):
        height = settings.height + rng.uniform(-1, 1) * settings.height_spread
        starts.append((height, rng.uniform(-1, 1) * settings.pitch_spread))
    drops = []
    for first in range(0, settings.drops, BATCH):
        batch = starts[first:first + BATCH]
        runs = [drop_run(params, factory(), height=h, pitch=p, leg_angle=leg_angle, seed=seed) for h, p in batch]
        report = None if progress is None else (lambda done, first=first, n=len(batch):
                                                progress(first + done * n, settings.drops))
        logs = run_batch(params, settings.model, runs, workers=workers, progress=report)
        drops.extend(timed_drop(landed(log, f"drop {first + i + 1} of {settings.drops}, from {h * 100:.1f} cm"), h, p)
                     for i, (log, (h, p)) in enumerate(zip(logs, batch)))
    stance_ms = np.array([d.stance_time * 1e3 for d in drops])
    k_total = params.total_stiffness
    radial = params.leg.compliance_angle == 0.0        # the damped spring-mass describes a radial leg only
    damped = [slip.drop_stance_time(params.sprung_mass, k_total, 6 * params.leg.damping, params.sim.gravity, d.height) * 1e3
              if radial else None for d in drops]
    return DropResult(
        drops=[{"drop": i + 1, "height_m": d.height, "pitch_deg": math.degrees(d.pitch),
                "touchdown_ms": d.touchdown * 1e3, "liftoff_ms": d.liftoff * 1e3,
                "stance_time_ms": d.stance_time * 1e3, "damped_model_ms": m}
               for i, (d, m) in enumerate(zip(drops, damped))],
        stance_time_ms={**{k: v for k, v in mean_std(stance_ms).items() if k != "n"}, "per_drop": stance_ms.tolist()},
        eq20_ms=slip.stance_time(params.total_mass, k_total) * 1e3,
        damped_model_ms={"mean": float(np.mean(damped)) if radial else None},
        settings={"drops": settings.drops, "height_m": settings.height, "height_spread_m": settings.height_spread,
                  "pitch_spread_deg": math.degrees(settings.pitch_spread),
                  "leg_angle_deg": np.degrees(leg_angle).tolist(), "seed": seed, "model": settings.model,
                  "controller": settings.controller},
    )


@dataclass
class DropResult(Result):
    """Each drop's stance time (Table 8's columns) and their statistics beside Eq. 20 and Table 8."""

    drops: list[dict]
    stance_time_ms: dict
    eq20_ms: float
    damped_model_ms: dict
    settings: dict

    stem = "drop_test"
    title = "Drop test (Table 8): stance time from toe contact"
    columns = ("drop", "height_m", "pitch_deg", "touchdown_ms", "liftoff_ms", "stance_time_ms", "damped_model_ms")

    def to_json(self) -> dict:
        return {"drops": self.drops, "stance_time_ms": self.stance_time_ms, "eq20_ms": self.eq20_ms,
                "damped_model_ms": self.damped_model_ms, "table8_ms": TABLE8, "settings": self.settings}

    def rows(self) -> list[dict]:
        return self.drops

    def report(self) -> str:
        s, damped = self.stance_time_ms, self.damped_model_ms["mean"]
        return (super().report() + "\n"
                + f"stance time {s['mean']:.1f} +- {s['std']:.1f} ms (std); Eq. 20 pi*sqrt(m/k) = {self.eq20_ms:.1f} ms; "
                + (f"damped spring-mass with gravity = {damped:.1f} ms; " if damped is not None
                   else "damped spring-mass: radial legs only; ")
                + f"Table 8: {TABLE8['mean']:.1f} +- {TABLE8['std']:.1f} ms")


TABLE8 = {**mean_std(TABLE8_STANCE_MS), "min": min(TABLE8_STANCE_MS), "max": max(TABLE8_STANCE_MS)}

EXPERIMENT = register(Experiment(
    name="drop-test",
    description="Drop the robot flat from --height with its hips held at --leg-angle and measure the stance time "
                "from the toes' contact (Table 8). Compares with Eq. 20 and the damped spring-mass model.",
    settings=DropSettings, run=drop_test, legs="four-bar", out="runs/drop-test", progress="drop",
    batched=True))
