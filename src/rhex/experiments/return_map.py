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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rhex.control.pronk import PronkController  # noqa: E402
from rhex.errors import ExperimentFailed  # noqa: E402
from rhex.experiments.drop_test import drop_log, pronk_touchdown_angles  # noqa: E402
from rhex.experiments.gait import MIN_FLIGHT, merge_gaps  # noqa: E402
from rhex.model import slip  # noqa: E402
from rhex.params import RobotParams  # noqa: E402
from rhex.simulation import Simulation  # noqa: E402
from rhex.experiments.figures import save_figure  # noqa: E402

RELEASE_CLEARANCE = 0.002   # m: toes this far above the floor at release (chosen: lands within 2 ms)
MAX_STANCE = 0.5            # s: a stance this long is no hop (the robot has stalled or is shuffling); the run ends


def one_stance(params: RobotParams, *, forward_speed: float, vertical_speed: float, kind: str = "sagittal",
               seed: int = 0) -> dict:
    """Land level at (``forward_speed``, ``vertical_speed``) m/s under the pronking controller; return
    the measured touchdown and liftoff states (SI; ``liftoff`` None if the toes never leave)."""
    if not vertical_speed < 0:
        raise ValueError(f"vertical_speed must be negative (landing), got {vertical_speed}")
    sim = Simulation(params, kind, seed=seed)
    release_speed = -math.sqrt(max(vertical_speed ** 2 - 2 * params.sim.gravity * RELEASE_CLEARANCE, 0.0))
    log = drop_log(sim, PronkController(params, airborne=True), height=RELEASE_CLEARANCE,
                   leg_angle=pronk_touchdown_angles(sim.robot), forward_speed=forward_speed,
                   vertical_speed=release_speed, linger=MIN_FLIGHT, max_stance=MAX_STANCE)
    stances = merge_gaps(log.contact().any(axis=1), int(round(MIN_FLIGHT / log.period)))
    if not stances:
        raise ExperimentFailed("return map: the robot never touched the floor")
    a, b = stances[0]
    pose = log.body_pose()

    def at(k: int) -> dict:
        return {"forward_speed_mps": float(pose["vx_mps"][k]), "vertical_speed_mps": float(pose["vz_mps"][k]),
                "pitch_deg": math.degrees(float(pose["pitch_rad"][k]))}

    left = b < log.n
    return {"touchdown": at(a), "liftoff": at(b) if left else None,
            "stance_time_s": (b - a) * log.period if left else None}


def return_map(params: RobotParams, dampings: Sequence[float], *, tilts: Sequence[float] | None = None,
               forward_speeds: Sequence[float] = (1.0,), vertical_speed: float = -0.6, kind: str = "sagittal",
               progress: Callable[[int], None] | None = None) -> dict:
    """One stance per forward speed (m/s), spring tilt (rad, default the parameters') and leg damping (N*s/m
    per leg). Each row compares the measured vertical restitution with the passive radial spring-mass
    rebound at the same damping and touchdown speed."""
    tilts = [params.leg.compliance_angle] if tilts is None else list(tilts)
    rows = []
    for v in forward_speeds:
        for tilt in tilts:
            for c in dampings:
                p = params.with_overrides({"leg.damping": float(c), "leg.compliance_angle": float(tilt)})
                m, k = p.sprung_mass, p.total_stiffness
                s = one_stance(p, forward_speed=float(v), vertical_speed=vertical_speed, kind=kind)
                td, lo = s["touchdown"], s["liftoff"]
                v_td = td["vertical_speed_mps"]
                _, v_passive = slip.rebound(m, k, 6 * c, p.sim.gravity, -v_td)
                rows.append({
                    "forward_speed_mps": float(v),
                    "compliance_angle_deg": math.degrees(tilt),
                    "damping_nspm": float(c),
                    "damping_ratio": 6 * c / (2 * math.sqrt(k * m)),
                    "touchdown_vx_mps": td["forward_speed_mps"], "touchdown_vz_mps": v_td,
                    "liftoff_vx_mps": None if lo is None else lo["forward_speed_mps"],
                    "liftoff_vz_mps": None if lo is None else lo["vertical_speed_mps"],
                    "liftoff_pitch_deg": None if lo is None else lo["pitch_deg"],
                    "stance_time_ms": None if lo is None else s["stance_time_s"] * 1e3,
                    "restitution": None if lo is None else lo["vertical_speed_mps"] / -v_td,
                    "passive_restitution": v_passive / -v_td,
                })
                if progress is not None:
                    progress(len(rows))
    return {"rows": rows, "settings": {"forward_speeds_mps": [float(v) for v in forward_speeds],
                                       "compliance_angles_deg": [math.degrees(t) for t in tilts],
                                       "vertical_speed_mps": vertical_speed, "model": kind,
                                       "stiffness_npm": params.leg.stiffness}}


def restitution_figure(result: dict, path: Path) -> None:
    """Vertical restitution against leg damping, per forward speed and spring tilt, with the passive radial
    spring-mass rebound; a sustained pronk needs 1."""
    fig, ax = plt.subplots(figsize=(6, 4))
    rows = result["rows"]
    settings = result["settings"]
    for v in settings["forward_speeds_mps"]:
        for tilt in settings["compliance_angles_deg"]:
            mine = sorted((r for r in rows if r["forward_speed_mps"] == v and r["compliance_angle_deg"] == tilt),
                          key=lambda r: r["damping_nspm"])
            ax.plot([r["damping_nspm"] for r in mine],
                    [np.nan if r["restitution"] is None else r["restitution"] for r in mine],
                    "o-", label=f"pronking controller, {v:g} m/s, spring tilt {tilt:.0f} deg")
    first = settings["forward_speeds_mps"][0], settings["compliance_angles_deg"][0]
    passive = sorted((r for r in rows if (r["forward_speed_mps"], r["compliance_angle_deg"]) == first),
                     key=lambda r: r["damping_nspm"])
    ax.plot([r["damping_nspm"] for r in passive], [r["passive_restitution"] for r in passive], "k--",
            label="passive radial spring-mass legs")
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xlabel("leg damping per leg (N s/m)")
    ax.set_ylabel("vertical restitution (1)")
    ax.legend(fontsize=8)
    save_figure(fig, path)
