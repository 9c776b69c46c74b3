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


def one_stance(params: RobotParams, *, forward_speed: float, vertical_speed: float, kind: str = "sagittal",
               seed: int = 0) -> dict:
    """Land level at (``forward_speed``, ``vertical_speed``) m/s under the pronking controller; return
    the measured touchdown state, the stance's ``outcome`` (:data:`OUTCOMES`), the liftoff state (SI; None
    unless the outcome is ``liftoff``) and the stance time (s, touchdown to the toes leaving; None unless
    they left: ``liftoff`` or ``leaves moving down``)."""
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

    outcome, _ = stance_outcome(pose["vx_mps"], pose["vz_mps"], log.body_clearance(), (a, b), log.n)
    return {"touchdown": at(a), "outcome": outcome, "liftoff": at(b) if outcome == LIFTOFF else None,
            "stance_time_s": (b - a) * log.period if outcome in (LIFTOFF, LEAVES_MOVING_DOWN) else None}


def return_map(params: RobotParams, dampings: Sequence[float], *, tilts: Sequence[float] | None = None,
               forward_speeds: Sequence[float] = (1.0,), vertical_speed: float = -0.6, kind: str = "sagittal",
               progress: Callable[[int], None] | None = None) -> dict:
    """One stance per forward speed (m/s), spring tilt (rad, default the parameters') and leg damping (N*s/m
    per leg). Each row gives the stance's ``outcome`` and compares the measured vertical restitution with the
    passive radial spring-mass rebound at the same damping and touchdown speed; a stance that does not lift
    off (any outcome but ``liftoff``) has no liftoff state or restitution (None), and a stance time only if
    its toes left the floor (``leaves moving down``)."""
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
                    "outcome": s["outcome"],
                    "liftoff_vx_mps": None if lo is None else lo["forward_speed_mps"],
                    "liftoff_vz_mps": None if lo is None else lo["vertical_speed_mps"],
                    "liftoff_pitch_deg": None if lo is None else lo["pitch_deg"],
                    "stance_time_ms": None if s["stance_time_s"] is None else s["stance_time_s"] * 1e3,
                    "restitution": None if lo is None else lo["vertical_speed_mps"] / -v_td,
                    "passive_restitution": v_passive / -v_td,
                })
                if progress is not None:
                    progress(len(rows))
    return {"rows": rows, "settings": {"forward_speeds_mps": [float(v) for v in forward_speeds],
                                       "compliance_angles_deg": [math.degrees(t) for t in tilts],
                                       "vertical_speed_mps": vertical_speed, "model": kind,
                                       "stiffness_npm": params.leg.stiffness}}


NO_LIFTOFF_MARKERS = {FALLS_BACK: "v", SKIDS_TO_A_STOP: ">", LEAVES_MOVING_DOWN: "x", BODY_HITS_FLOOR: "X"}


def restitution_figure(result: dict, path: Path) -> None:
    """Vertical restitution against leg damping, per forward speed and spring tilt, with the passive radial
    spring-mass rebound; a sustained pronk needs 1. A stance that does not lift off has no restitution: it is
    marked in a strip below the plot ("no liftoff"), at its damping, in its series' colour and on its series'
    own row, with its outcome's marker (legend)."""
    rows = result["rows"]
    settings = result["settings"]
    if any(r["outcome"] != LIFTOFF for r in rows):
        fig, (ax, strip) = plt.subplots(2, 1, figsize=(6, 5), sharex=True, gridspec_kw={"height_ratios": [4, 1]})
    else:
        fig, ax = plt.subplots(figsize=(6, 4))
        strip = None
    missed = set()
    series = 0
    for v in settings["forward_speeds_mps"]:
        for tilt in settings["compliance_angles_deg"]:
            mine = sorted((r for r in rows if r["forward_speed_mps"] == v and r["compliance_angle_deg"] == tilt),
                          key=lambda r: r["damping_nspm"])
            line, = ax.plot([r["damping_nspm"] for r in mine],
                            [np.nan if r["restitution"] is None else r["restitution"] for r in mine],
                            "o-", label=f"pronking controller, {v:g} m/s, spring tilt {tilt:.0f} deg")
            for r in mine:
                if r["outcome"] != LIFTOFF:
                    strip.plot(r["damping_nspm"], series, NO_LIFTOFF_MARKERS.get(r["outcome"], "s"),
                               color=line.get_color(), ms=7, ls="none")
                    missed.add(r["outcome"])
            series += 1
    for outcome in (o for o in OUTCOMES if o in missed):
        ax.plot([], [], NO_LIFTOFF_MARKERS.get(outcome, "s"), color="k", ls="none",
                label=f"{outcome}: no liftoff, no restitution")
    first = settings["forward_speeds_mps"][0], settings["compliance_angles_deg"][0]
    passive = sorted((r for r in rows if (r["forward_speed_mps"], r["compliance_angle_deg"]) == first),
                     key=lambda r: r["damping_nspm"])
    ax.plot([r["damping_nspm"] for r in passive], [r["passive_restitution"] for r in passive], "k--",
            label="passive radial spring-mass legs")
    ax.axhline(1.0, color="grey", lw=0.8)
    if strip is not None:
        strip.set_ylim(-0.7, series - 0.3)
        strip.set_yticks([])
        strip.set_ylabel("no liftoff", fontsize=8)
    (ax if strip is None else strip).set_xlabel("leg damping per leg (N s/m)")
    ax.set_ylabel("vertical restitution (1)")
    ax.legend(fontsize=8)
    save_figure(fig, path)
