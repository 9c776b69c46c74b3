"""One pronking stance as a map from touchdown to liftoff: can the gait sustain its hops? (§4.1-4.3)

A pronk is periodic only if each stance gives back the vertical speed it
took. A robot that lands at v_z = -0.6 m/s (Fig. 45's -0.57 m/s; ~100 ms
flights, §4.5) must leave at about +0.6 m/s, so its vertical restitution
(liftoff over touchdown speed) must be 1. Passive radial legs give the damped
spring-mass rebound with gravity (:func:`rhex.model.slip.rebound`): with
Table 9's 16.28 N*s/m per leg (damping ratio 0.16) that is 0.35 from
-0.6 m/s. The damping alone would return 0.60 per half period; gravity takes
more, as the decayed oscillation about the loaded spring's equilibrium has
less speed left where the leg unloads. The hips must make up the rest. A
radial leg couples hip torque into the spring only through its angle; a
four-bar leg, whose spring axis is tilted (``leg.compliance_angle``), loads
its spring with the hip's thrust.

This experiment lands the robot at a chosen forward and vertical speed, level,
with the legs at the Table 7 touchdown angles and the pronking controller in
flight, and runs one stance, once for each leg damping and spring tilt asked
for, and reports the liftoff state beside the passive radial leg's rebound.

Not every stance is a hop. Each gets an outcome (:data:`OUTCOMES`, decided by
:func:`stance_outcome`): only a ``liftoff`` has liftoff speeds and a
restitution; the others are named for how the hop died.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rhex.control.pronk import PronkController
from rhex.errors import ExperimentFailed
from rhex.experiments.contract import Experiment, Progress, Result, level_floor_only, register
from rhex.experiments.drop_test import drop_run, landed, pronk_touchdown_angles
from rhex.experiments.gait import MIN_FLIGHT
from rhex.series import merge_gaps
from rhex.model import MODEL_KINDS, model_kind, slip
from rhex.params import TABLE9_LEG_DAMPING, LegParams, RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import RunLog, run_batch

RELEASE_CLEARANCE = 0.002   # m: toes this far above the floor at release (chosen: lands within 2 ms)
MAX_STANCE = 0.5            # s: a stance this long is no hop (the robot has stalled or is shuffling); the run ends
RISING_SPEED = 0.05         # m/s: the body counts as rising once its vertical speed exceeds this in the stance
                            # (chosen, a margin so a jolt at the bottom of the stance is no apex: over touchdowns
                            # at 0-2 m/s by -0.1 to -2 m/s on both leg sets, no body that lifted off slowed to
                            # 0 m/s after first rising, even with no margin)
STOPPED_SPEED = 0.1         # m/s: forward speed at or below this at the time limit has been lost (chosen)

LIFTOFF = "liftoff"
FALLS_BACK = "falls back"
SKIDS_TO_A_STOP = "skids to a stop"
LEAVES_MOVING_DOWN = "leaves moving down"
BODY_HITS_FLOOR = "body hits the floor"
OUTCOMES = {
    LIFTOFF: "the toes leave the floor with the body moving up (vertical speed > 0), before any of the below: "
             "a hop, the only outcome with liftoff speeds and a restitution",
    FALLS_BACK: f"the body rose (vertical speed > {RISING_SPEED:g} m/s) and stopped rising (vertical speed <= 0) "
                "with a toe still on the floor: its apex came in the stance; or the legs stayed loaded, the body "
                f"never rising, until the run's {MAX_STANCE:g} s limit with its forward speed kept (or none to lose)",
    SKIDS_TO_A_STOP: f"the legs stayed loaded, the body never rising, until the run's {MAX_STANCE:g} s limit, "
                     f"and the forward speed was lost: it touched down faster than {STOPPED_SPEED:g} m/s and is "
                     f"at most {STOPPED_SPEED:g} m/s (or moving backwards) at the limit",
    LEAVES_MOVING_DOWN: "the toes leave the floor while the body's vertical speed is zero or negative, the body "
                        "not having risen and come down again in the stance (that is falls back): e.g. toes that "
                        "bounce off while the legs are still compressing",
    BODY_HITS_FLOOR: "the body box touches the floor during the stance, before any of the above",
}
"""How a stance can end; the first event decides. A non-liftoff has no liftoff speeds and no restitution."""


def stance_outcome(vx: np.ndarray, vz: np.ndarray, body_clearance: np.ndarray, stance: tuple[int, int],
                   n: int) -> tuple[str, int]:
    """The outcome (:data:`OUTCOMES`) of the stance on rows ``stance`` = (a, b) of an n-row log whose body
    forward and vertical speeds (m/s) and body clearance (m) are given, and the row that decided it: b for
    ``liftoff`` and ``leaves moving down``, the apex for ``falls back`` after a rise, the strike for
    ``body hits the floor``, n for the time limit (b == n: the toes never left). The first event wins."""
    a, b = stance
    events = [(b, "left")]                                        # b == n: the run's time limit
    rising = np.flatnonzero(vz[a:b] > RISING_SPEED)
    if rising.size:
        k_rise = a + int(rising[0])
        apex = np.flatnonzero(vz[k_rise:b] <= 0.0)
        if apex.size:
            events.append((k_rise + int(apex[0]), FALLS_BACK))
    struck = np.flatnonzero(body_clearance[a:b] <= 0.0)
    if struck.size:
        events.append((a + int(struck[0]), BODY_HITS_FLOOR))
    k, what = min(events, key=lambda e: (e[0], e[1] != BODY_HITS_FLOOR))   # a strike on the apex row wins
    if what != "left":
        return what, k
    if b < n:
        return (LIFTOFF if vz[b] > 0.0 else LEAVES_MOVING_DOWN), b
    return (SKIDS_TO_A_STOP if vx[a] > STOPPED_SPEED >= vx[n - 1] else FALLS_BACK), n


def stances(params: RobotParams, forward_speeds: Sequence[float], *, vertical_speed: float, kind: str = "sagittal",
             seed: int = 0, workers: int = 1) -> list[dict]:
    """Land level at each of ``forward_speeds`` with ``vertical_speed`` m/s under the pronking controller (one
    batch); per landing, the measured touchdown state, the stance's ``outcome`` (:data:`OUTCOMES`), the liftoff
    state (SI; None unless the outcome is ``liftoff``) and the stance time (s, touchdown to the toes leaving;
    None unless they left: ``liftoff`` or ``leaves moving down``)."""
    if not vertical_speed < 0:
        raise ValueError(f"vertical_speed must be negative (landing), got {vertical_speed}")
    release_speed = -math.sqrt(max(vertical_speed ** 2 - 2 * params.sim.gravity * RELEASE_CLEARANCE, 0.0))
    runs = [drop_run(params, PronkController(params, airborne=True), height=RELEASE_CLEARANCE,
                     leg_angle=pronk_touchdown_angles(model_kind(kind)), forward_speed=forward_speed,
                     vertical_speed=release_speed, linger=MIN_FLIGHT, max_stance=MAX_STANCE, seed=seed)
            for forward_speed in forward_speeds]
    logs = run_batch(params, kind, runs, workers=workers)
    return [_stance(landed(log, f"the landing at {v:g} m/s forward")) for log, v in zip(logs, forward_speeds)]


def _stance(log: RunLog) -> dict:
    stances = merge_gaps(log.contact().any(axis=1), int(round(MIN_FLIGHT / log.period)))
    if not stances:
        raise ExperimentFailed("return map: the robot never touched the floor")
    a, b = stances[0]
    pose = log.body_pose()

    def at(k: int) -> dict:
        return {"forward_speed_mps": float(pose["vx_mps"][k]), "vertical_speed_mps": float(pose["vz_mps"][k]),
                "pitch_deg": math.degrees(float(pose["pitch_rad"][k]))}

    outcome, _ = stance_outcome(pose["vx_mps"], pose["vz_mps"], log.body_clearance(), (a, b), log.n)
    return {"touchdown": at(a), "outcome": outcome, "liftoff": at(b) if outcome == LIFTOFF else None,
            "stance_time_s": (b - a) * log.period if outcome in (LIFTOFF, LEAVES_MOVING_DOWN) else None}


TILT_LIMIT = next(f.metadata["high"] for f in dataclasses.fields(LegParams) if f.name == "compliance_angle")  # rad


@dataclass(frozen=True)
class ReturnMapSettings(Settings):
    """The touchdowns and the legs to try: every forward speed with every spring tilt and leg damping."""

    forward_speed: tuple[float, ...] | None = setting(None, "m/s", "forward speed at touchdown, default 1",
                                                      low=0.0, low_open=False, high=2.0, optional=True, repeat=True,
                                                      metavar="M/S")
    vertical_speed: float = setting(-0.6, "m/s", "vertical speed at touchdown, negative (Fig. 45's -0.57)", low=-2.0,
                                    low_open=False, high=-0.05, high_open=True, metavar="M/S")
    damping: tuple[float, ...] | None = setting(None, "N*s/m", "leg damping per leg, default Table 9's 16.28 read "
                                                "per leg, per leg pair and for the six legs (16.28, 8.14, 2.71) "
                                                "and the parameters'", optional=True, repeat=True, metavar="NS/M")
    compliance_angle: tuple[float, ...] | None = setting(None, "rad", "tilt of the leg spring's axis, default 0 (the "
                                                         "radial leg) and the parameters'", edge="deg",
                                                         low=-TILT_LIMIT, low_open=False, high=TILT_LIMIT,
                                                         optional=True, repeat=True)
    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)

    def grid(self, params: RobotParams) -> tuple[list[float], list[float], list[float]]:
        """The forward speeds (m/s), spring tilts (rad) and leg dampings (N*s/m) to try, the defaults filled in
        from ``params``."""
        speeds = list(self.forward_speed or (1.0,))
        tilts = list(self.compliance_angle or sorted({0.0, params.leg.compliance_angle}))
        dampings = list(self.damping or sorted({TABLE9_LEG_DAMPING, TABLE9_LEG_DAMPING / 2, TABLE9_LEG_DAMPING / 6,
                                                params.leg.damping}, reverse=True))
        return speeds, tilts, dampings

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        level_floor_only(params, "each stance lands where the robot stands, on the level ground every terrain keeps "
                         "there")


def return_map(params: RobotParams, settings: ReturnMapSettings = ReturnMapSettings(), *, seed: int = 0,
               progress: Progress | None = None, workers: int = 1) -> ReturnMap:
    """One stance per forward speed, spring tilt and leg damping (:meth:`ReturnMapSettings.grid`). Each row
    gives the stance's ``outcome`` and compares the measured vertical restitution with the passive radial
    spring-mass rebound at the same damping and touchdown speed; a stance that does not lift off (any outcome
    but ``liftoff``) has no liftoff state or restitution (None), and a stance time only if its toes left the
    floor (``leaves moving down``)."""
    speeds, tilts, dampings = settings.grid(params)
    total = len(speeds) * len(tilts) * len(dampings)
    legs, landings = {}, {}              # per leg (tilt, damping): its parameters, and its landings at every speed
    for tilt in tilts:
        for c in dampings:
            p = legs[tilt, c] = params.with_overrides({"leg.damping": float(c), "leg.compliance_angle": float(tilt)})
            landings[tilt, c] = stances(p, [float(v) for v in speeds], vertical_speed=settings.vertical_speed,
                                        kind=settings.model, seed=seed, workers=workers)
            if progress is not None:
                progress(len(landings) * len(speeds), total)
    rows = []
    for i, v in enumerate(speeds):
        for tilt in tilts:
            for c in dampings:
                p, s = legs[tilt, c], landings[tilt, c][i]
                m, k = p.sprung_mass, p.total_stiffness
                td, lo = s["touchdown"], s["liftoff"]
                v_td = td["vertical_speed_mps"]
                _, v_passive = slip.rebound(m, k, 6 * c, p.sim.gravity, -v_td)
                rows.append({
                    "forward_speed_mps": float(v),
                    "compliance_angle_deg": math.degrees(tilt),
                    "damping_nspm": float(c),
                    "damping_ratio": 6 * c / (2 * math.sqrt(k * m)),
                    "touchdown_vx_mps": td["forward_speed_mps"], "touchdown_vz_mps": v_td,
                    "outcome": s["outcome"],
                    "liftoff_vx_mps": None if lo is None else lo["forward_speed_mps"],
                    "liftoff_vz_mps": None if lo is None else lo["vertical_speed_mps"],
                    "liftoff_pitch_deg": None if lo is None else lo["pitch_deg"],
                    "stance_time_ms": None if s["stance_time_s"] is None else s["stance_time_s"] * 1e3,
                    "restitution": None if lo is None else lo["vertical_speed_mps"] / -v_td,
                    "passive_restitution": v_passive / -v_td,
                })
    return ReturnMap(rows, [float(v) for v in speeds], [math.degrees(t) for t in tilts], settings.vertical_speed,
                     settings.model, params.leg.stiffness)


@dataclass
class ReturnMap(Result):
    """One row per stance (``stances``), the forward speeds (m/s) and spring tilts (deg) they were run at, and
    the touchdown's vertical speed (m/s), the model and the leg stiffness (N/m per leg)."""

    stances: list[dict]
    forward_speeds: list[float]
    compliance_angles_deg: list[float]
    vertical_speed: float
    model: str
    stiffness: float
    folder: Path | None = None     # where write() put the files

    stem = "return_map"
    columns = ("forward_speed_mps", "compliance_angle_deg", "damping_nspm", "damping_ratio", "touchdown_vz_mps",
               "outcome", "liftoff_vx_mps", "liftoff_vz_mps", "liftoff_pitch_deg", "stance_time_ms", "restitution",
               "passive_restitution")

    @property
    def title(self) -> str:
        return (f"Return map: one pronking stance from touchdown at vz = {self.vertical_speed:g} m/s "
                "(restitution = liftoff vz / -touchdown vz; 1 sustains the hop)")

    def to_json(self) -> dict:
        return {"rows": self.stances, "settings": {"forward_speeds_mps": self.forward_speeds,
                                                   "compliance_angles_deg": self.compliance_angles_deg,
                                                   "vertical_speed_mps": self.vertical_speed, "model": self.model,
                                                   "stiffness_npm": self.stiffness}}

    def rows(self) -> list[dict]:
        return self.stances

    def write(self, out: Path | None) -> list[Path]:
        self.folder = out
        return super().write(out)

    def figures(self, out: Path | None) -> list[Path]:
        from rhex.plotting.return_map import restitution_figure

        restitution_figure(self, out / "restitution.png", liftoff=LIFTOFF, outcomes=OUTCOMES)
        return [out / "restitution.png"]

    def report(self) -> str:
        """The table, what each outcome other than a liftoff means, and the files written."""
        missed = sorted({r["outcome"] for r in self.stances} - {LIFTOFF}, key=list(OUTCOMES).index)
        return "\n".join([super().report(),
                          *(f"{outcome}: {OUTCOMES[outcome]} (no liftoff state or restitution: -)" for outcome in missed),
                          f"wrote {self.folder}/return_map.csv, return_map.json and restitution.png"])


EXPERIMENT = register(Experiment(
    name="return-map",
    description="Land the robot level at --forward-speed and --vertical-speed with its legs at the Table 7 "
                "touchdown angles under the pronking controller and run one stance, once per --damping value "
                "(N*s/m per leg; default: Table 9's 16.28 read per leg, per leg pair and for the six legs "
                "together, and the parameters' own) and --compliance-angle (deg; default: the radial leg and "
                "the parameters' tilt); each replaces the parameters' value for its stance. "
                "A sustained pronk needs a vertical restitution (liftoff over touchdown speed) of 1 and the "
                "forward speed kept; the passive radial spring-mass rebound is shown beside it. Each stance's "
                "outcome is 'liftoff' or names how the hop died instead ("
                + "; ".join(f"'{o}'" for o in OUTCOMES if o != LIFTOFF)
                + "); only a liftoff has liftoff speeds and a restitution.",
    settings=ReturnMapSettings, run=return_map, legs="four-bar", out="runs/return-map", progress="stance",
    batched=True))
