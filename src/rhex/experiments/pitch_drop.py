"""The pitch-control drop test (§5.4, Fig. 52-58): drop the robot level, control its pitch in stance, catch it.

The rig of Fig. 52, simulated on the sagittal model: the robot is released at
zero pitch and pitch rate, its lowest toe ``height`` above the floor, springs
unloaded and legs held at the method's posture; it lands, bounces and flies,
and the "wrangle" catches it at the apex of its first flight after liftoff
(the body's vertical velocity back to zero), or ``timeout`` s after release
if it never flies (a toe's brief skip off the floor that touches down again
before the body stops rising is not a flight).

* kinematic: every leg at the touchdown angle; in stance the commanded
  moment through Eq. 32 (:class:`rhex.control.pitch_control.KinematicPitchDrop`);
* plane: the legs at the Eq. 34 angles of the touchdown plane, held through
  flight and stance (:class:`rhex.control.pitch_control.TouchdownPlaneDrop`).

The controllers find touchdown from the estimated motor current, never from
contact. Reported pitch and pitch rate are the simulation's true ones (the
attitude estimator of rhex.estimation is not wired to the simulation yet);
touchdown and liftoff are true contact events, for analysis only. Pitch is
about +y, positive nose down (the thesis's is nose up: see
:mod:`rhex.control.pitch_control`).

What it shows (defaults: 25 cm drop, linoleum, seed 0). The stance is a
pitch oscillation on the leg springs about as long as the bounce, so a moment
held through the stance shows as pitch at liftoff, while the pitch rate at
liftoff swings back. This is why the §5.5 check uses the pitch at liftoff
less the zero command's (the thesis's aim, ch. 6: "the pitch of the robot at
takeoff"). Kinematic, 10 deg (``rhex pitch-drop``): N = -100, +100 N*m move it
-4.9 and +0.3 deg, and -50, +50 N*m move it -1.8 and +1.5 deg. At +-100 the
front (resp. rear) toe skids 24 (16) mm and that leg leaves the stance model.
Pitch is controlled, but the nose-up command (the thesis's positive) is the
stronger, the reverse of §5.5. Plane, middle legs at 15 deg
(``--method plane``): -1, +1 deg move it +1.5 and -1.6 deg. At 21 deg,
``--planes=-2,0,2`` moves it +3.1 and -3.9 deg: front toes first, nose up.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rhex.control.interface import Controller  # noqa: E402
from rhex.control.pitch_control import (FRONT, REAR, THESIS_EQ32_INERTIA, THESIS_REACTION_FACTOR,  # noqa: E402
                                        KinematicPitchDrop, StanceGeometry, TouchdownPlaneDrop, check_moment,
                                        reaction_factor, touchdown_plane_angles)
from rhex.errors import ExperimentFailed  # noqa: E402
from rhex.experiments.drop_test import release_height  # noqa: E402
from rhex.experiments.gait import crossing_time  # noqa: E402
from rhex.params import RobotParams  # noqa: E402
from rhex.simulation import InitialState, RunLog, Simulation  # noqa: E402
from rhex.experiments.figures import save_figure  # noqa: E402

METHODS = ("kinematic", "plane")
THESIS_MOMENTS = (-100.0, 0.0, 100.0)        # N*m (§5.4; symmetric, so the same set in the thesis's sign and ours)
THESIS_TOUCHDOWN_ANGLE = math.radians(10.0)  # rad (§5.4)
THESIS_MIDDLE_ANGLE = math.radians(15.0)     # rad (§5.4)
# §5.4's +-2 deg planes are out of reach at its 15 deg middle angle (-1.09 to +1.54 deg here,
# rhex.control.pitch_control); chosen: +-1 deg, the largest whole degrees inside that reach.
REACHABLE_PLANES = (math.radians(-1.0), 0.0, math.radians(1.0))


@dataclass(frozen=True)
class RigSettings:
    """The drop rig (Fig. 52): release height, how long to wait for a flight, the sensor-noise seed."""

    height: float = 0.25    # m, lowest toe above the floor at release (chosen: the Table 8 drop test's height)
    timeout: float = 0.6    # s after release: a robot that has not flown by then is caught anyway (chosen)
    seed: int = 0           # bus-voltage noise


@dataclass(frozen=True)
class Trial:
    """One drop's command, log, controller and the rig's events (s from release; None if it did not happen)."""

    method: str
    command: float            # N*m (kinematic) or rad (plane), this package's sign
    hip_angles: np.ndarray    # rad, front, middle, rear at release
    log: RunLog
    controller: Controller
    touchdown: float
    liftoff: float | None
    caught: str               # "apex" (the wrangle caught the first flight) or "timeout" (it never flew)


def drop(params: RobotParams, method: str, command: float, angle: float, settings: RigSettings = RigSettings()) -> Trial:
    """One drop: ``command`` N*m at touchdown angle ``angle`` (kinematic), or plane ``command`` rad with the
    middle leg at ``angle`` (plane); angles in rad, toes ahead positive."""
    if method == "kinematic":
        check_moment(command, angle, params)
        hips = np.full(3, -angle)
        controller: Controller = KinematicPitchDrop(params, command, hips[[0, 1, 2, 0, 1, 2]])
    elif method == "plane":
        hips = touchdown_plane_angles(angle, command, params)
        controller = TouchdownPlaneDrop(params, hips[[0, 1, 2, 0, 1, 2]])
    else:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    sim = Simulation(params, "sagittal", seed=settings.seed)
    toe_geoms, r = sim.robot.toe_geoms, params.leg.toe_radius
    rig = {"landed": False, "bounce": False, "caught": "timeout"}

    def wrangle(data, t: float) -> bool:
        """Catch the robot at the apex of its first bounce (true contact: the rig's view, not the robot's)."""
        touching = bool(np.any(data.geom_xpos[toe_geoms, 2] - r <= 0.0))
        if touching:
            rig["landed"], rig["bounce"] = True, False
        elif rig["landed"] and not rig["bounce"]:
            rig["bounce"] = data.qvel[1] > 0.0     # qvel[1]: vertical speed; rising: a flight, not a toe skip
        elif rig["bounce"] and data.qvel[1] <= 0.0:
            rig["caught"] = "apex"
            return True
        return False

    fall = math.sqrt(2 * settings.height / params.sim.gravity)
    log = sim.run(controller, fall + settings.timeout, stop=wrangle,
                  initial=InitialState(hip_angles=tuple(hips), height=release_height(params, hips, settings.height)))
    if not log.complete:
        raise log.failure
    touchdown, liftoff = _events(log, flew=rig["caught"] == "apex")
    return Trial(method, command, hips, log, controller, touchdown, liftoff, str(rig["caught"]))


def _events(log: RunLog, *, flew: bool) -> tuple[float, float | None]:
    """First touchdown of any toe and the liftoff of the flight the wrangle caught (s, interpolated)."""
    lowest = log.toe_clearance().min(axis=1)
    down = np.flatnonzero(lowest <= 0.0)
    if down.size == 0:
        raise ExperimentFailed("pitch drop: no toe touched the floor")
    touchdown = crossing_time(log.time, lowest, int(down[0]))
    if not flew:
        return touchdown, None
    return touchdown, crossing_time(log.time, lowest, int(down[-1]) + 1)


def summarise(trial: Trial) -> dict:
    """The trial's row: pitch and pitch rate at liftoff, the peak pitch rate after impact, the touchdown
    order and, for the kinematic method, the torques it asked and how often the drives saturated."""
    log, ctl = trial.log, trial.controller
    pose = log.body_pose()
    t, pitch, rate = log.time, pose["pitch_rad"], pose["pitch_rate_radps"]
    after = t >= trial.touchdown
    peak = int(np.argmax(np.where(after, np.abs(rate), -1.0)))
    contact = log.contact()
    first = [float(t[np.flatnonzero(contact[:, j])[0]]) if contact[:, j].any() else None for j in range(3)]
    detected = ctl.touchdown_time[[0, 1, 2]]
    row = {
        "method": trial.method,
        "hip_front_deg": math.degrees(trial.hip_angles[0]), "hip_middle_deg": math.degrees(trial.hip_angles[1]),
        "hip_rear_deg": math.degrees(trial.hip_angles[2]),
        "touchdown_ms": trial.touchdown * 1e3,
        "touchdown_front_ms": _ms(first[0]), "touchdown_middle_ms": _ms(first[1]), "touchdown_rear_ms": _ms(first[2]),
        "detected_front_ms": _ms(detected[0]), "detected_middle_ms": _ms(detected[1]),
        "detected_rear_ms": _ms(detected[2]),
        "liftoff_ms": _ms(trial.liftoff),
        "stance_ms": _ms(None if trial.liftoff is None else trial.liftoff - trial.touchdown),
        "pitch_liftoff_deg": _at(t, pitch, trial.liftoff, math.degrees),
        "pitch_rate_liftoff_dps": _at(t, rate, trial.liftoff, math.degrees),
        "peak_pitch_rate_dps": math.degrees(rate[peak]), "peak_pitch_rate_ms": float(t[peak]) * 1e3,
        "pitch_caught_deg": math.degrees(pitch[-1]), "caught_ms": float(t[-1]) * 1e3, "caught_at": trial.caught,
    }
    if trial.method == "kinematic":
        row.update({"moment_nm": trial.command, "moment_thesis_sign_nm": -trial.command + 0.0,
                    "stance_window_ms": ctl.window * 1e3,
                    "window_start_ms": _ms(ctl.stance_start),
                    "saturated_front": _share(ctl.saturated_steps[FRONT], ctl.stance_steps),
                    "saturated_rear": _share(ctl.saturated_steps[REAR], ctl.stance_steps),
                    "front_left_model": bool(ctl.dropped[FRONT].any()), "rear_left_model": bool(ctl.dropped[REAR].any())})
    else:
        row.update({"plane_deg": math.degrees(trial.command), "middle_angle_deg": -math.degrees(trial.hip_angles[1])})
    return row


def _ms(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value) * 1e3


def _at(t: np.ndarray, series: np.ndarray, when: float | None, unit: Callable[[float], float]) -> float | None:
    return None if when is None else unit(float(np.interp(when, t, series)))


def _share(steps: np.ndarray, total: int) -> float:
    return float(steps.mean() / total) if total else 0.0


def pitch_drop(params: RobotParams, method: str, commands: Sequence[float], angle: float,
               settings: RigSettings = RigSettings(),
               progress: Callable[[int], None] | None = None) -> tuple[dict, list[Trial]]:
    """Every command's drop, its row, and the §5.5 comparison (commands in N*m or rad, this package's sign)."""
    trials = []
    for i, command in enumerate(commands):
        trials.append(drop(params, method, command, angle, settings))
        if progress is not None:
            progress(i + 1)
    rows = [summarise(tr) for tr in trials]
    geometry = StanceGeometry.of(params)
    result = {
        "method": method, "trials": rows, "findings": findings(method, rows),
        "settings": {"method": method, "height_m": settings.height, "timeout_s": settings.timeout,
                     "seed": settings.seed, "model": "sagittal",
                     ("touchdown_angle_deg" if method == "kinematic" else "middle_angle_deg"): math.degrees(angle)},
        "pitch_sign": "about +y, positive nose down; the thesis's pitch and moments are nose-up positive",
    }
    if method == "kinematic":
        result["reaction_factor"] = {
            "used": geometry.reaction, "source": "Eq. 32 with Table 9's body.pitch_inertia, body.mass, body.length/2",
            "thesis": THESIS_REACTION_FACTOR,
            "thesis_from": reaction_factor(THESIS_EQ32_INERTIA, 7.6, 0.2),
        }
    return result, trials


def findings(method: str, rows: list[dict]) -> dict:
    """§5.5 against the drops. The measure is the pitch at liftoff ("the pitch of the robot at takeoff", ch. 6)
    less the zero command's. Expected signs: a positive moment turns the nose down (kinematic); front toes
    first (positive plane) make the body pivot about them and the nose rise (§5.3's pivot hypothesis).
    For the kinematic method: is the nose-down command (the thesis's negative one) the stronger?"""
    key = "moment_nm" if method == "kinematic" else "plane_deg"
    expected = 1.0 if method == "kinematic" else -1.0
    flew = [r for r in rows if r["pitch_liftoff_deg"] is not None]
    zero = next((r for r in flew if r[key] == 0.0), None)
    out: dict = {"measure": "pitch at liftoff less the zero command's, deg",
                 "expected_sign_per_positive_command": expected}
    if zero is None or len(flew) < 2:
        out["controls_pitch"] = None
        out["verdict"] = "not decided: needs the zero command and another one whose drop flew"
        return out
    effects = {r[key]: r["pitch_liftoff_deg"] - zero["pitch_liftoff_deg"] for r in flew if r[key] != 0.0}
    out["effect_deg"] = {f"{c:+g}": e for c, e in effects.items()}
    out["controls_pitch"] = all(e * c * expected > 0.0 for c, e in effects.items())
    moved = ", ".join(f"{c:+g}: {e:+.2f} deg" for c, e in effects.items())
    words = [f"{'controls' if out['controls_pitch'] else 'does not control'} pitch at liftoff ({moved}; expected "
             f"sign {'+' if expected > 0 else '-'} per positive command)"]
    if method == "kinematic":
        down = [abs(e) for c, e in effects.items() if c > 0]
        up = [abs(e) for c, e in effects.items() if c < 0]
        if down and up:
            out["nose_down_effect_deg"], out["nose_up_effect_deg"] = max(down), max(up)
            out["thesis_negative_stronger"] = max(down) > max(up)
            words.append(f"the nose-down command (thesis's negative) moves it {max(down):.2f} deg, the nose-up one "
                         f"(thesis's positive) {max(up):.2f} deg: §5.5's 'stronger for negative commands' "
                         f"{'reproduces' if out['thesis_negative_stronger'] else 'does not reproduce'}")
    out["verdict"] = "; ".join(words)
    return out


def label(trial: Trial) -> str:
    """A trial's name in files and legends (this package's sign)."""
    if trial.method == "kinematic":
        return f"moment_{trial.command:+g}Nm"
    return f"plane_{math.degrees(trial.command):+g}deg"


def legend(trial: Trial) -> str:
    if trial.method == "kinematic":
        return f"N = {trial.command:+g} N*m (thesis {-trial.command + 0.0:+g})"
    return f"plane {math.degrees(trial.command):+g} deg"


def plot_trial(trial: Trial, path: Path) -> None:
    """Fig. 53-58 style: pitch and pitch rate (deg, deg/s; + nose down) against time after touchdown, the
    stance (true contact) shaded, the kinematic method's torque window marked."""
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    _draw(axes, trial, "k")
    log = trial.log
    on = log.contact().any(axis=1)
    t = log.time - trial.touchdown
    for ax in axes:
        ax.fill_between(t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color="0.9", lw=0, label="stance")
        if trial.method == "kinematic" and trial.controller.stance_start is not None:
            start = trial.controller.stance_start - trial.touchdown
            ax.axvspan(start, start + trial.controller.window, fill=False, hatch="//", ec="tab:orange", lw=0,
                       label="torque window")
    axes[0].legend(fontsize="small", loc="best")
    method = "Kinematic pitch control" if trial.method == "kinematic" else "Touchdown plane control"
    fig.suptitle(f"{method}, {legend(trial)} (cf. Fig. {'53-55' if trial.method == 'kinematic' else '56-58'})")
    save_figure(fig, path)


def plot_overlay(trials: Sequence[Trial], path: Path) -> None:
    """Every command's pitch and pitch rate on one pair of axes, aligned at touchdown."""
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for i, trial in enumerate(trials):
        _draw(axes, trial, f"C{i}", name=legend(trial))
    axes[0].legend(fontsize="small", loc="best")
    method = "Kinematic pitch control" if trials[0].method == "kinematic" else "Touchdown plane control"
    fig.suptitle(f"{method}: every command (cf. Fig. {'53-55' if trials[0].method == 'kinematic' else '56-58'})")
    save_figure(fig, path)


def _draw(axes, trial: Trial, colour: str, name: str | None = None) -> None:
    pose = trial.log.body_pose()
    t = trial.log.time - trial.touchdown
    axes[0].plot(t, np.degrees(pose["pitch_rad"]), color=colour, label=name)
    axes[1].plot(t, np.degrees(pose["pitch_rate_radps"]), color=colour)
    if trial.liftoff is not None:
        for ax in axes:
            ax.axvline(trial.liftoff - trial.touchdown, color=colour, ls=":", lw=0.8)
    axes[0].set_ylabel("pitch (deg, + nose down)")
    axes[1].set_ylabel("pitch rate (deg/s)")
    axes[1].set_xlabel("time after touchdown (s); dotted: liftoff")


