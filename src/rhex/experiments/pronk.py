"""One pronking run (§4.5-4.6): stand, pronk with the Table 7 gait, optionally stop back to standing.

The controller is the thesis's open-loop pronk (``table7``, the default) or the closed loop of
:mod:`rhex.control.closed_loop` (``closed-loop``: the same machine under speed and heading feedback on
the robot's own sensors, with the VG941-3D gyro fitted, and the accelerometer when it fuses gravity;
``--speed``, and in 3D ``--yaw-rate`` and ``--turn-angle``, command it). The summary's ``sensors`` names the
presets fitted (:func:`rhex.simulation.fitted_sensors`).

The summary is of the steady gait: the start-up, from the gait's start until the hops settle
(:class:`rhex.experiments.gait.StartUp`: SETTLE_HOPS clean hops in a row, at most SETTLE_S), is
reported on its own with its toe stubs, falls and missed touchdowns, and ``failure`` names a failure of
the steady gait only. Besides speed, power, specific resistance (§4.8) and stance and flight times
(Table 6), the summary holds the touchdown detection's performance against true contact (§4.5,
:mod:`rhex.experiments.touchdown_eval`) and each stance's energy balance
(:mod:`rhex.experiments.stance_energy`). Files: the log (``timeseries.parquet``, or ``timeseries.csv`` with
``format="csv"``; every ``log_every``-th row), ``run.json`` (what ran, the log file and the summary), the
figures of Fig. 40, 41, 42/45 and 46 and the contact diagram (each leg's stances, the flights).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from rhex.control.closed_loop import MIN_REST, ClosedLoopPronk, ClosedLoopSettings
from rhex.control.pronk import STATES, TABLE7_FRONT, PronkController, PronkGait, ServoGains
from rhex.control.touchdown import TouchdownSettings
from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, SimulationRun, register
from rhex.experiments.gait import MIN_FLIGHT, SETTLE_HOPS, StartUp, gait_summary
from rhex.experiments.speed_trials import TABLE6
from rhex.experiments.stance_energy import stance_energy
from rhex.experiments.touchdown_eval import touchdown_performance
from rhex.model import MODEL_KINDS
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.simulation import Simulation, fitted_sensors
from rhex.simulation.log_file import format_setting, log_every_setting
from rhex.simulation.pushes import push_setting, pushes_of
from rhex.tables import format_table

CONTROLLERS = ("table7", "closed-loop")
FIGURE_SPAN = 1.0      # s of steady gait in Fig. 40's redraw (about five hops: single stances can be told apart)
FIG41_SPAN = 2.0       # s in Fig. 41's redraw (the thesis's 2 m trial at ~1 m/s)
FIG45_PLATEAU = -0.57  # m/s: Fig. 45's stance plateau "of constant velocity near -0.57 m/s" (§4.9)
SWEEP_END_FIG37 = math.radians(-18 + 39.7)   # rad: Fig. 37's sweep, 39.7 deg from -theta_td (control.pronk docstring)
SETTLE_S = 2.5   # s: the longest start-up (gait.StartUp; chosen: a dozen hops; they settle 1.2-2.0 s after the start)
MEASURE_S = 1.0  # s of pronking at least to measure (chosen: about five hops)



@dataclass(frozen=True)
class PronkSettings(Settings):
    """A pronking run: model, how long, when the gait starts and stops, and the controller's settings."""

    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    controller: str = setting("table7", "", "table7: the thesis's open-loop pronk (§4.5-4.6); closed-loop: speed "
                              "and heading feedback on the robot's own sensors (rhex.control.closed_loop)",
                              choices=CONTROLLERS)
    speed: float | None = setting(None, "m/s", "closed loop: the commanded forward speed (default 1 m/s)",
                                  optional=True, low=0.0, high=2.0)
    yaw_rate: float | None = setting(None, "rad/s", "closed loop, 3D model: the commanded yaw rate, + to the left",
                                     optional=True, edge="deg/s", low=-math.radians(90), low_open=False,
                                     high=math.radians(90))
    turn_angle: float | None = setting(None, "rad", "closed loop, 3D model: turn this far at --yaw-rate, then go "
                                       "straight", optional=True, edge="deg", low=-math.pi, high=math.pi)
    closed_loop: ClosedLoopSettings = setting(doc="the closed loop's commands and gains (rhex.control.closed_loop); "
                                                  "--speed, --yaw-rate and --turn-angle apply on top",
                                              default_factory=ClosedLoopSettings, cli=False)
    duration: float = setting(10.0, "s", "simulated time", high=3600.0)
    start: float = setting(0.2, "s", "start pronking at this time", low=0.0, low_open=False)
    stop: float | None = setting(None, "s", "stop pronking at this time and stand", optional=True)
    gait: PronkGait = setting(doc="override a Table 7 gait value (SI inside; degrees and deg/s here), e.g. "
                                  "--gait front.touchdown_angle=20", default_factory=PronkGait)
    gains: ServoGains = setting(doc="the servo gains per phase (§4.5)", default_factory=ServoGains, cli=False)
    touchdown: TouchdownSettings = setting(doc="the current-based touchdown detector (§4.5, Fig. 36)",
                                           default_factory=TouchdownSettings, cli=False)
    format: str = format_setting()
    log_every: int = log_every_setting()
    push: tuple[str, ...] = push_setting()

    def check(self, name: Namer) -> None:
        loop_only = [f for f in ("speed", "yaw_rate", "turn_angle") if getattr(self, f) is not None]
        if loop_only and self.controller != "closed-loop":
            raise InputError(f"{name.of(loop_only[0])} is a command of the closed-loop pronk; give "
                             f"{name.of('controller')} = closed-loop, or leave it out")
        turning = [f for f in ("yaw_rate", "turn_angle") if getattr(self, f) is not None]
        if turning and self.model != "3d":
            raise InputError(f"{name.of(turning[0])} turns the 3D model; the sagittal model cannot turn "
                             f"(give {name.of('model')} = 3d)")
        if self.turn_angle is not None and (not self.yaw_rate or self.turn_angle * self.yaw_rate < 0.0):
            raise InputError(f"{name.of('turn_angle')} = {name.show('turn_angle', self.turn_angle)} needs a "
                             f"{name.of('yaw_rate')} of the same sign (the turn is made at that rate)")
        if self.controller == "closed-loop" and self.start < MIN_REST:
            raise InputError(f"{name.of('start')} = {name.show('start', self.start)} is too early for the closed "
                             f"loop: it averages its gyro's bias standing first (§3.3); allowed: at least "
                             f"{MIN_REST:g} s")
        pushes_of(self.push, name.of("push"), duration=self.duration, planar=self.model == "sagittal")
        self.loop_settings()                                   # the commands on top of a settings file's closed loop
        if self.stop is not None and not self.start < self.stop <= self.duration:
            raise InputError(f"{name.of('stop')} = {name.show('stop', self.stop)} is out of range; allowed: after "
                             f"{name.of('start')} = {name.show('start', self.start)}, up to {name.of('duration')}")
        end, what = (self.duration, "duration") if self.stop is None else (self.stop, "stop")
        if end < self.start + SETTLE_S + MEASURE_S:
            raise InputError(f"{name.of(what)} = {name.show(what, end)} is too short: the gait needs at least "
                             f"{self.start + SETTLE_S + MEASURE_S:.4g} s ({name.of('start')}, then {SETTLE_S:g} s of "
                             f"start-up and {MEASURE_S:g} s to measure)")

    def loop_settings(self) -> ClosedLoopSettings:
        """The closed loop's settings, with this run's commands on top."""
        given = {f: getattr(self, f) for f in ("speed", "yaw_rate", "turn_angle") if getattr(self, f) is not None}
        return self.closed_loop.with_changes(given, prefix="closed_loop.")

    def to_dict(self) -> dict:
        """As :meth:`Settings.to_dict`, ``closed_loop`` as the run has it: its commands on top."""
        return {**super().to_dict(), "closed_loop": self.loop_settings().to_dict()}

    def make_controller(self, params: RobotParams) -> PronkController:
        if self.controller == "closed-loop":
            return ClosedLoopPronk(params, self.loop_settings(), front=self.gait.front, back=self.gait.back,
                                   gains=self.gains, touchdown=self.touchdown, start_time=self.start,
                                   stop_time=self.stop)
        return PronkController(params, self.gait.front, self.gait.back, gains=self.gains, touchdown=self.touchdown,
                               start_time=self.start, stop_time=self.stop)


def pronk(params: RobotParams, settings: PronkSettings = PronkSettings(), *, seed: int = 0,
          progress: Progress | None = None) -> PronkRun:
    """Pronk for ``settings.duration`` s and summarise the steady gait (module docstring)."""
    controller = settings.make_controller(params)
    sensors = fitted_sensors(controller)
    sim = Simulation(params, settings.model, seed=seed, **sensors)
    log = sim.run(controller, settings.duration, pushes=pushes_of(settings.push),
                  progress=None if progress is None else lambda t: progress(t, settings.duration))
    startup = StartUp.of(log, settings.start, cap=SETTLE_S, end=settings.stop)
    summary = gait_summary(log, end=settings.stop, startup=startup)
    summary["touchdown_detection"] = touchdown_performance(log, start=startup.end)
    summary["stance_energy"] = stance_energy(log, start=startup.end)
    summary["sensors"] = {name: None if spec is None else spec.slug for name, spec in sensors.items()}
    summary["pushes"] = [{"impulse_ns": push.impulse, "time_s": push.at(settings.duration, seed, i),
                          "direction": list(push.direction)} for i, push in enumerate(pushes_of(settings.push))]
    if isinstance(controller, ClosedLoopPronk):      # the gait it ran: its speed schedule's, its back trim, its gains
        summary["gait_run"] = {"front": controller.front.to_dict(), "back": controller.back.to_dict(),
                               "gains": controller.gains.to_dict(),
                               "launch_landing_s": None if math.isnan(controller.launch_landing) else
                               controller.launch_landing,
                               "slippery_floor": controller.slippery_floor,    # then, from the sixth landing,
                                                                               # the back group lands steeper
                               "grippy_floor": controller.grippy_floor}        # then the grippy speed's gait
    return PronkRun(log, summary, settings, params, seed)


@dataclass
class PronkRun(SimulationRun):
    """A pronking run: its log and the summary of its steady gait (``summary``: the JSON)."""

    settings: PronkSettings
    experiment = "pronk"

    def figures(self, out: Path | None) -> list[Path]:
        from rhex.plotting import gait as figures
        from rhex.plotting.contact import contact_diagram

        paths = [out / name for name in ("leg1_trajectory.png", "electrical.png", "vertical_orbit.png",
                                         "horizontal_motion.png", "contact_diagram.png")]
        settled = self.summary["startup"]["end_s"]
        angles = {"Table 7: touchdown, -theta_td": -TABLE7_FRONT.touchdown_angle, "Fig. 37: sweep's end": SWEEP_END_FIG37}
        if self.settings.gait.front.touchdown_angle != TABLE7_FRONT.touchdown_angle:
            angles["this run's -theta_td"] = -self.settings.gait.front.touchdown_angle
        figures.leg_trajectory(self.log, paths[0], leg=1, state_names=STATES, start=settled, span=FIGURE_SPAN,
                               thesis_angles=angles, reproduces="Fig. 40")
        figures.electrical(self.log, paths[1], start=settled, span=FIG41_SPAN, thesis_power=TABLE6["power_w"],
                           reproduces="Fig. 41")
        figures.vertical_orbit(self.log, paths[2], start=settled, thesis_plateau=FIG45_PLATEAU)
        figures.horizontal_motion(self.log, paths[3], thesis_speed=TABLE6["speed_mps"])
        contact_diagram(self.log.time, self.log.contact(), self.log.robot.kind, paths[4], min_gap=MIN_FLIGHT,
                        start=settled)
        return paths

    def rows(self) -> list[dict]:
        s = self.summary
        hopped = s["hops"] > 0
        rows = [
            {"quantity": "mean speed", "value": s["speed_mps"], "unit": "m/s"},
            {"quantity": "mean electrical power", "value": s["power_w"], "unit": "W"},
            {"quantity": "specific resistance", "value": s["specific_resistance"], "unit": "1"},
            {"quantity": "stance time", "value": s["stance_time_ms"]["mean"] if hopped else NO_HOPS_CELL, "unit": "ms"},
            {"quantity": "flight time", "value": s["flight_time_ms"]["mean"] if hopped else NO_HOPS_CELL, "unit": "ms"},
            {"quantity": "hops", "value": s["hops"], "unit": ""},
            {"quantity": "pitch min / max", "value": f"{s['pitch_deg']['min']:.1f} / {s['pitch_deg']['max']:.1f}", "unit": "deg"},
        ]
        rc = s["retraction_clearance"]
        rows += [
            {"quantity": f"retracting toe under its hip, {' / '.join(rc)}", "unit": "mm",
             "value": _legs(rc, "under_hip_m", 1e3)},
            {"quantity": f"its clearance per degree nose down, {' / '.join(rc)}", "unit": "mm/deg",
             "value": _legs(rc, "clearance_per_deg_m", 1e3, digits=1)},
            {"quantity": f"ground a toe passes lower than 2 cm, {' / '.join(rc)}", "unit": "%",
             "value": _legs(rc, "below_2cm", 100.0)},
        ]
        td = s["touchdown_detection"]
        rows += [
            {"quantity": "touchdown detection latency, median / 95 %", "unit": "ms",
             "value": _pair(td["latency_ms"]["median"], td["latency_ms"]["p95"]) if hopped else NO_HOPS_CELL},
            {"quantity": "missed / false touchdowns", "unit": "per 100 hops",
             "value": _pair(td["missed_per_100_hops"], td["false_per_100_hops"]) if hopped else NO_HOPS_CELL},
        ]
        se = s["stance_energy"]
        if se["stances"]:
            rows.append({"quantity": "per stance: hip work / damping / other losses", "unit": "J",
                         "value": f"{se['hip_work_j']['mean']:.2f} / {se['damping_loss_j']['mean']:.2f} / "
                                  f"{se['other_losses_j']['mean']:.2f}"})
            rows.append({"quantity": "vertical speed at touchdown / liftoff", "unit": "m/s",
                         "value": f"{se['touchdown_vertical_speed_mps']['mean']:.2f} / "
                                  f"{se['liftoff_vertical_speed_mps']['mean']:.2f}"})
        if "roll_deg" in s:
            rows += [
                {"quantity": "roll min / max", "value": f"{s['roll_deg']['min']:.1f} / {s['roll_deg']['max']:.1f}", "unit": "deg"},
                {"quantity": "yaw drift", "value": s["yaw_drift_deg_per_s"], "unit": "deg/s"},
                {"quantity": "sideways drift", "value": s["lateral_drift_m"], "unit": "m"},
            ]
        return rows

    def report(self) -> str:
        s = self.summary
        lines = [format_table(self.rows(), ["quantity", "value", "unit"],
                              title=f"rhex pronk: {self.settings.model} model, {s['window_s']:.1f} s after start-up"),
                 _startup_line(s["startup"])]
        stubs = s["toe_stubs"]
        lines.append(f"failure: {s['failure'] or 'none'} ({stubs} toe stub{'' if stubs == 1 else 's'} after the start-up)")
        if s["hops"] == 0 and s["failure"] != s["note"]:
            lines.append(s["note"])
        lines.append(f"wrote {self.log_file}, run.json and 5 figures")
        return "\n".join(lines)

    def status(self) -> tuple[int, str | None]:
        if not self.log.complete:
            return 1, f"{self.log.failure}; the partial log in {self.folder} is marked incomplete"
        if self.summary["failure"]:
            return 3, f"the steady gait failed: {self.summary['failure']}"
        return 0, None


NO_HOPS_CELL = "no hops"   # a table cell where there is nothing to average


def _legs(clearance: dict, key: str, scale: float, digits: int = 0) -> str:
    """A retraction clearance's ``key`` per leg position, ``"front / middle / rear"``, times ``scale`` to ``digits``
    decimals, ``-`` where there is none (NaN)."""
    return " / ".join("-" if math.isnan(leg[key]) else f"{leg[key] * scale:.{digits}f}" for leg in clearance.values())


def _pair(a: float | None, b: float | None) -> str:
    """``"a / b"`` to 0.1, ``-`` for a value that is None (nothing to average)."""
    return " / ".join("-" if v is None else f"{v:.1f}" for v in (a, b))


def _startup_line(startup: dict) -> str:
    """One line: how long the start-up lasted, how it ended, and its events."""
    how = "the hops settled" if startup["settled"] else f"cut at {SETTLE_S:g} s: the hops did not settle"
    counts = [f"{startup[key]} {name}{'' if startup[key] == 1 else 's'}"
              for key, name in (("toe_stubs", "toe stub"), ("falls", "fall"), ("missed_touchdowns", "missed touchdown"))]
    first: dict[str, float] = {}
    for e in startup["events"]:
        first.setdefault(e["event"], e["time_s"])
    when = ", ".join(f"first {event} at t = {t:.3f} s" for event, t in first.items())
    return (f"start-up: {startup['duration_s']:.2f} s to t = {startup['end_s']:.3f} s ({how}): "
            f"{', '.join(counts)}{'; ' + when if when else ''}")


EXPERIMENT = register(Experiment(
    name="pronk",
    description="Start standing, pronk (open-loop controller of §4.5, Table 7 gait; or --controller closed-loop:\n"
                "speed and heading feedback on the robot's own sensors) and optionally stop back to standing;\n"
                "write the log (timeseries.parquet, or timeseries.csv with --format csv), run.json,\n"
                "the figures of Fig. 40, 41, 42/45 and 46 and the contact diagram.\n\n"
                f"The summary is of the steady gait. The start-up, from --start until the hops settle ({SETTLE_HOPS}\n"
                f"clean hops in a row: spring-mass stances, no toe stub, no fall; at most {SETTLE_S:g} s), is\n"
                "reported on its own with its toe stubs, falls and missed touchdowns; the failure line names\n"
                "a failure of the steady gait only.",
    epilog="exit status:\n"
           "  0    the steady gait did not fail\n"
           "  1    the simulation stopped early (diverged; its partial log is kept), or the run could\n"
           "       not be measured\n"
           "  2    bad input (nothing is written)\n"
           "  3    the steady gait failed: a fall or toe stub after the start-up, or no hops at all\n"
           "  130  interrupted (Ctrl-C)",
    settings=PronkSettings, run=pronk, legs="four-bar", out="runs/pronk", progress="s", partial_log=True))
