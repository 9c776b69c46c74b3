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

import numpy as np

from rhex.control.interface import Controller
from rhex.control.legs import FRONT_PAIR, REAR_PAIR
from rhex.control.pitch_control import (MAX_LEG_ANGLE, SINGULAR_ANGLE, THESIS_EQ32_HALF_LENGTH, THESIS_EQ32_INERTIA,
                                        THESIS_EQ32_MASS,
                                        THESIS_REACTION_FACTOR, KinematicPitchDrop, StanceGeometry,
                                        TouchdownPlaneDrop, check_moment, reaction_factor, touchdown_plane_angles)
from rhex.errors import ExperimentFailed, InputError
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.drop_test import release_height
from rhex.experiments.gait import crossing_time
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import BodyState, InitialState, Run, RunLog, StopCondition, run_batch
from rhex.simulation.log_file import file_name, format_setting, log_every_setting, write_log
from rhex.tables import format_table

METHODS = ("kinematic", "plane")
THESIS_MOMENTS = (-100.0, 0.0, 100.0)        # N*m (§5.4; symmetric, so the same set in the thesis's sign and ours)
THESIS_TOUCHDOWN_ANGLE = math.radians(10.0)  # rad (§5.4)
THESIS_MIDDLE_ANGLE = math.radians(15.0)     # rad (§5.4)
# §5.4's +-2 deg planes are out of reach at its 15 deg middle angle (-1.09 to +1.54 deg here,
# rhex.control.pitch_control); chosen: +-1 deg, the largest whole degrees inside that reach.
REACHABLE_PLANES = (math.radians(-1.0), 0.0, math.radians(1.0))
MAX_COMMANDS = 20
THESIS_ANGLE = {"kinematic": THESIS_TOUCHDOWN_ANGLE, "plane": THESIS_MIDDLE_ANGLE}   # rad, each method's posture
# §5.4's figure of each (method, command in the thesis's sign: N*m nose up, or plane deg). Fig. 53-55 are
# +100, -100, 0 N*m (captions); of Fig. 56-58 only 57's caption survives (-2 deg), so 56 and 58 are taken in
# the order the text lists the planes, "+-2 degrees and zero", which Fig. 53-55 follow too.
THESIS_FIGURES = {("kinematic", 100.0): "Fig. 53", ("kinematic", -100.0): "Fig. 54", ("kinematic", 0.0): "Fig. 55",
                  ("plane", 2.0): "Fig. 56", ("plane", -2.0): "Fig. 57", ("plane", 0.0): "Fig. 58"}
# The settings of each method; those of the other method must stay unset.
METHOD_SETTINGS = {"kinematic": ("moments", "touchdown_angle"), "plane": ("planes", "middle_angle")}


@dataclass(frozen=True)
class PitchDropSettings(Settings):
    """The method, its commands and posture (unset: §5.4's), and the drop rig of Fig. 52."""

    method: str = setting("kinematic", "", "kinematic pitch control (Eq. 24-33) or touchdown plane control (Eq. 34)",
                          choices=METHODS)
    moments: tuple[float, ...] | None = setting(None, "N*m", "kinematic: pitch moments to command, positive nose down "
                                                "(default -100,0,100, §5.4); write --moments=-100,0,100", low=None,
                                                optional=True, sep=",", metavar="N,N,...")
    touchdown_angle: float | None = setting(None, "rad", "kinematic: every leg's angle at touchdown, toes ahead "
                                            "(default 10, §5.4; below 3 the legs are in §5.2's singular posture)",
                                            edge="deg", low=SINGULAR_ANGLE, low_open=False, high=MAX_LEG_ANGLE,
                                            optional=True)
    planes: tuple[float, ...] | None = setting(None, "rad", "plane: touchdown plane angles, positive = front toes "
                                               "lower (default -1,0,1: §5.4's -2,0,2 are beyond the legs' reach at "
                                               "15 deg)", edge="deg", low=-math.pi / 4, high=math.pi / 4,
                                               high_open=True, optional=True, sep=",", metavar="DEG,DEG,...")
    middle_angle: float | None = setting(None, "rad", "plane: the middle legs' angle at touchdown, toes ahead "
                                         "(default 15, §5.4)", edge="deg", low=0.0, low_open=False,
                                         high=MAX_LEG_ANGLE, optional=True)
    height: float = setting(0.25, "m", "release height of the lowest toe above the floor (chosen: the Table 8 drop "
                            "test's)", edge="cm", low=0.01, low_open=False, high=1.0)
    timeout: float = setting(0.6, "s", "after release: a robot that has not flown by then is caught anyway (chosen)",
                             high=10.0, cli=False)
    format: str = format_setting()
    log_every: int = log_every_setting()

    def check(self, name: Namer) -> None:
        for method, fields in METHOD_SETTINGS.items():
            for field in fields:
                if method != self.method and getattr(self, field) is not None:
                    raise InputError(f"{name.of(field)} applies to {name.of('method')} {method}, not to "
                                     f"{name.of('method')} {self.method}")
        field = METHOD_SETTINGS[self.method][0]
        given = getattr(self, field)
        if given is not None:
            if not 1 <= len(given) <= MAX_COMMANDS:
                raise InputError(f"{name.of(field)} has {len(given)} values; allowed: 1 to {MAX_COMMANDS}")
            if len(set(given)) != len(given):
                raise InputError(f"{name.of(field)} repeats a value: "
                                 f"{', '.join(name.show(field, v) for v in given)}")

    def check_robot(self, params: RobotParams, name: Namer) -> None:
        """Every command within the robot's reach: Eq. 32's torques within the motors' (kinematic), the plane
        within the legs' (plane)."""
        for command in self.commands:
            if self.method == "kinematic":
                check_moment(command, self.angle, params)
            else:
                touchdown_plane_angles(self.angle, command, params)

    @property
    def commands(self) -> tuple[float, ...]:
        """The commands, N*m (kinematic) or rad (plane), this package's sign (-0 made 0)."""
        if self.method == "kinematic":
            given, default = self.moments, THESIS_MOMENTS
        else:
            given, default = self.planes, REACHABLE_PLANES
        return tuple(c + 0.0 for c in (default if given is None else given))

    @property
    def angle(self) -> float:
        """The posture angle, rad, toes ahead: every leg's at touchdown (kinematic), the middle legs' (plane)."""
        if self.method == "kinematic":
            return THESIS_TOUCHDOWN_ANGLE if self.touchdown_angle is None else self.touchdown_angle
        return THESIS_MIDDLE_ANGLE if self.middle_angle is None else self.middle_angle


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


def drops(params: RobotParams, commands: Sequence[float], settings: PitchDropSettings = PitchDropSettings(), *,
          seed: int = 0, workers: int = 1) -> list[Trial]:
    """One drop per command (one batch): ``command`` N*m at the touchdown angle (kinematic), or plane ``command``
    rad with the middle leg at the middle angle (plane); ``seed``: the bus-voltage noise."""
    method, angle = settings.method, settings.angle
    runs, setups = [], []
    for command in commands:
        if method == "kinematic":
            check_moment(command, angle, params)
            hips = np.full(3, -angle)
            controller: Controller = KinematicPitchDrop(params, command, hips[[0, 1, 2, 0, 1, 2]])
        elif method == "plane":
            hips = touchdown_plane_angles(angle, command, params)
            controller = TouchdownPlaneDrop(params, hips[[0, 1, 2, 0, 1, 2]])
        else:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        rig = {"landed": False, "bounce": False, "caught": "timeout"}
        fall = math.sqrt(2 * settings.height / params.sim.gravity)
        runs.append(Run(controller, fall + settings.timeout, stop=_wrangle(rig), seed=seed,
                        initial=InitialState(hip_angles=tuple(hips),
                                             height=release_height(params, hips, settings.height))))
        setups.append((command, hips, rig))
    trials = []
    for (command, hips, rig), run, log in zip(setups, runs, run_batch(params, "sagittal", runs, workers=workers)):
        if not log.complete:
            raise log.failure
        touchdown, liftoff = _events(log, flew=rig["caught"] == "apex")
        trials.append(Trial(method, command, hips, log, run.controller, touchdown, liftoff, str(rig["caught"])))
    return trials


def _wrangle(rig: dict) -> StopCondition:
    """Catch the robot at the apex of its first bounce (true contact: the rig's view, not the robot's)."""
    def wrangle(body: BodyState, t: float) -> bool:
        touching = bool(np.any(body.toe_clearance <= 0.0))
        if touching:
            rig["landed"], rig["bounce"] = True, False
        elif rig["landed"] and not rig["bounce"]:
            rig["bounce"] = body.vertical_speed > 0.0     # rising: a flight, not a toe skip
        elif rig["bounce"] and body.vertical_speed <= 0.0:
            rig["caught"] = "apex"
            return True
        return False
    return wrangle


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
                    "saturated_front": _share(ctl.saturated_steps[FRONT_PAIR], ctl.stance_steps),
                    "saturated_rear": _share(ctl.saturated_steps[REAR_PAIR], ctl.stance_steps),
                    "front_left_model": bool(ctl.dropped[FRONT_PAIR].any()), "rear_left_model": bool(ctl.dropped[REAR_PAIR].any())})
    else:
        row.update({"plane_deg": math.degrees(trial.command), "middle_angle_deg": -math.degrees(trial.hip_angles[1])})
    return row


def _ms(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value) * 1e3


def _at(t: np.ndarray, series: np.ndarray, when: float | None, unit: Callable[[float], float]) -> float | None:
    return None if when is None else unit(float(np.interp(when, t, series)))


def _share(steps: np.ndarray, total: int) -> float:
    return float(steps.mean() / total) if total else 0.0


def pitch_drop(params: RobotParams, settings: PitchDropSettings = PitchDropSettings(), *, seed: int = 0,
               progress: Progress | None = None, workers: int = 1) -> PitchDropResult:
    """Every command's drop, its row, and the §5.5 comparison (each command checked against the robot first,
    :meth:`PitchDropSettings.check_robot`)."""
    commands = settings.commands
    trials = drops(params, commands, settings, seed=seed, workers=workers)
    if progress is not None:
        progress(len(commands), len(commands))
    rows = [summarise(tr) for tr in trials]
    return PitchDropResult(settings, seed, trials, rows, findings(settings.method, rows),
                           StanceGeometry.of(params).reaction)


COLUMNS = {
    "kinematic": ("moment_nm", "moment_thesis_sign_nm", "touchdown_ms", "window_start_ms", "liftoff_ms", "stance_ms",
                  "pitch_liftoff_deg", "pitch_rate_liftoff_dps", "peak_pitch_rate_dps", "pitch_caught_deg",
                  "saturated_front", "saturated_rear", "front_left_model", "rear_left_model"),
    "plane": ("plane_deg", "hip_front_deg", "hip_middle_deg", "hip_rear_deg", "touchdown_front_ms",
              "touchdown_middle_ms", "touchdown_rear_ms", "detected_front_ms", "detected_middle_ms",
              "detected_rear_ms", "liftoff_ms", "stance_ms", "pitch_liftoff_deg", "pitch_rate_liftoff_dps",
              "peak_pitch_rate_dps", "pitch_caught_deg"),
}


@dataclass
class PitchDropResult(Result):
    """Each command's drop (its trial and row of :func:`summarise`), the §5.5 comparison of :func:`findings`
    and Eq. 32's reaction factor for the robot; files: the table, every trial's log and figure, an overlay."""

    settings: PitchDropSettings
    seed: int
    trials: list[Trial]
    summaries: list[dict]
    findings: dict
    reaction: float        # Eq. 32's c from Table 9's body.pitch_inertia, body.mass, body.length/2

    stem = "pitch_drop"

    @property
    def columns(self) -> tuple[str, ...]:
        return COLUMNS[self.settings.method]

    def rows(self) -> list[dict]:
        return self.summaries

    def to_json(self) -> dict:
        s = self.settings
        out = {
            "method": s.method, "trials": self.summaries, "findings": self.findings,
            "settings": {"method": s.method, "height_m": s.height, "timeout_s": s.timeout, "seed": self.seed,
                         "model": "sagittal",
                         ("touchdown_angle_deg" if s.method == "kinematic" else "middle_angle_deg"):
                             math.degrees(s.angle)},
            "pitch_sign": "about +y, positive nose down; the thesis's pitch and moments are nose-up positive",
        }
        if s.method == "kinematic":
            out["reaction_factor"] = {
                "used": self.reaction, "source": "Eq. 32 with Table 9's body.pitch_inertia, body.mass, body.length/2",
                "thesis": THESIS_REACTION_FACTOR, "thesis_from": reaction_factor(THESIS_EQ32_INERTIA, THESIS_EQ32_MASS,
                                                                             THESIS_EQ32_HALF_LENGTH),
            }
        return out

    def report(self) -> str:
        angle = math.degrees(self.settings.angle)
        if self.settings.method == "kinematic":
            title = (f"Kinematic pitch control drop test (§5.4), touchdown angle {angle:g} deg; N about +y, + nose "
                     "down (thesis sign = -N)")
        else:
            title = f"Touchdown plane drop test (§5.4), middle legs at {angle:g} deg; plane + = front toes lower"
        lines = [format_table(self.rows(), self.columns, title=title)]
        if self.settings.method == "kinematic":
            c = self.to_json()["reaction_factor"]
            lines.append(f"Eq. 32 reaction factor {c['used']:.3f} from Table 9 (thesis: {c['thesis']}, = 0.1/(0.1 + "
                         f"7.6*0.2^2) = {c['thesis_from']:.4f}, its I0 = 0.1 kg*m^2)")
        lines.append("§5.5 reports substantial control over pitch for both methods and, for the kinematic method, a "
                     "stronger response to negative commands (thesis sign).")
        lines.append(f"Here ({self.findings['measure']}): {self.findings['verdict']}")
        return "\n".join(lines)

    def write(self, out: Path | None) -> list[Path]:
        """The table and JSON, and every trial's log as ``timeseries_<label>.parquet`` (or ``.csv``: the settings'
        ``format``; every ``log_every``-th row)."""
        written = super().write(out)
        if out is None:
            return written
        for trial in self.trials:
            path = out / file_name(f"timeseries_{label(trial)}", self.settings.format)
            write_log(path, trial.log, log_every=self.settings.log_every)
            written.append(path)
        return written

    def figures(self, out: Path | None) -> list[Path]:
        """Each trial's pitch and pitch rate (Fig. 53-58 style) and every trial's on one figure."""
        if out is None:
            return []
        from rhex.plotting.pitch import plot_overlay, plot_trial

        paths = []
        posture = math.isclose(self.settings.angle, THESIS_ANGLE[self.settings.method])
        for trial in self.trials:
            thesis_command = -trial.command if trial.method == "kinematic" else math.degrees(trial.command)
            reproduces = THESIS_FIGURES.get((trial.method, round(thesis_command, 9))) if posture else None
            plot_trial(trial, out / f"{label(trial)}.png", reproduces=reproduces)
            paths.append(out / f"{label(trial)}.png")
        plot_overlay(self.trials, out / "pitch_drop_all.png")
        return [*paths, out / "pitch_drop_all.png"]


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


EXPERIMENT = register(Experiment(
    name="pitch-drop",
    description="The pitch-control drop tests of §5.4: release the sagittal robot level from --height, control its "
                "pitch in stance (kinematic: a commanded pitch moment through Eq. 32; plane: the toes on a touchdown "
                "plane, Eq. 34) and catch it at the apex of its first bounce. Per command: pitch and pitch rate at "
                "liftoff, the peak pitch rate after impact, figures like Fig. 53-58. Signs: pitch and moments about "
                "+y, positive nose down (the thesis's are nose up, so its +100 N*m is -100 here); planes positive = "
                "front toes lower; angles in degrees, toes ahead of the hips positive.",
    settings=PitchDropSettings, run=pitch_drop, out="runs/pitch-drop", progress="drop",
    epilog="exit status 1: a drop's simulation stopped early (diverged); no drop's files are written",
    batched=True))
