"""The environments' arguments as data (:mod:`rhex.settings`): unit, allowed range and source of each, one checker.

:class:`EnvSettings` holds every argument of :class:`rhex.envs.PronkEnv` but the robot's parameters and the
rendering's; :func:`env_settings` checks the keyword arguments an environment was given and returns them, or
raises one :class:`rhex.errors.InputError` naming the argument and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from rhex.control.closed_loop import MIN_REST, ClosedLoopSettings
from rhex.control.pronk import PronkGait, ServoGains
from rhex.control.touchdown import TouchdownSettings
from rhex.errors import InputError
from rhex.estimation.calibration_file import robot_calibration
from rhex.experiments.gait import FLIP_PITCH
from rhex.model.kinds import MODEL_KINDS
from rhex.model.terrain import parse_terrain
from rhex.params import LEG_SETS, SURFACE_NAMES
from rhex.sensing.gyro import PRESETS
from rhex.settings import Namer, Settings, setting
from rhex.simulation.pushes import pushes_of

ACTION_MODES = ("gait", "duty")
CONTROLLERS = ("table7", "closed-loop")
GAIT_VALUES = ("touchdown_angle", "speed_1", "speed_2", "split", "sweep_time")     # Table 7's, in the pronk's order
GROUPS = ("front", "back")


@dataclass(frozen=True)
class GaitResidual(Settings):
    """How far a stride's action may move each Table 7 value of either leg group: the action is a residual in
    ``[-limit, +limit]`` on the gait's value (SI; degrees at the edges)."""

    touchdown_angle: float = setting(math.radians(5), "rad", "theta_td's residual limit (chosen)", edge="deg",
                                     low=0.0, low_open=False, high=math.radians(20))
    speed_1: float = setting(math.radians(120), "rad/s", "theta_dot_1's residual limit (chosen)", edge="deg/s",
                             low=0.0, low_open=False, high=math.radians(600))
    speed_2: float = setting(math.radians(120), "rad/s", "theta_dot_2's residual limit (chosen)", edge="deg/s",
                             low=0.0, low_open=False, high=math.radians(600))
    split: float = setting(0.15, "1", "alpha's residual limit (chosen)", low=0.0, low_open=False, high=0.5)
    sweep_time: float = setting(0.03, "s", "t_swp's residual limit (chosen)", low=0.0, low_open=False, high=0.1)


@dataclass(frozen=True)
class EnvSettings(Settings):
    """A pronking environment's arguments (:class:`rhex.envs.PronkEnv` documents each)."""

    model: str = setting("sagittal", "", "sagittal-plane (§4.9) or full 3D model", choices=MODEL_KINDS)
    action_mode: str = setting("gait", "", "gait: a residual on Table 7 once per stride; duty: six duties",
                               choices=ACTION_MODES)
    controller: str = setting("table7", "", "gait mode: the pronk the residual acts on: table7, the thesis's open "
                              "loop, or closed-loop (rhex.control.closed_loop, commanded target_speed; needs the "
                              "gyro)", choices=CONTROLLERS)
    control_rate: float = setting(100.0, "Hz", "duty mode: actions per second (the 1 kHz loop holds each)",
                                  high=1000.0)
    legs: str = setting("four-bar", "", "the leg set (rhex.params.LEG_SETS; four-bar: the pronking legs)",
                        choices=tuple(LEG_SETS))
    surface: str = setting("linoleum", "", "ground surface preset (§4.7)", choices=SURFACE_NAMES)
    terrain: str = setting("flat", "", "the ground ahead: flat, slope:DEG, step:HEIGHT_CM@X_M or rough:RMS_CM[:SEED]")
    pushes: tuple[str, ...] = setting((), "", "impulses on the body, J@T[:DIR] (N*s at s from the episode's start)")
    gait: PronkGait = setting(doc="the gait the residual acts on (Table 7)", default_factory=PronkGait)
    residual: GaitResidual = setting(doc="the residual's limits, per Table 7 value", default_factory=GaitResidual)
    gains: ServoGains = setting(doc="the pronk's servo gains (rhex.control.pronk)", default_factory=ServoGains)
    touchdown: TouchdownSettings = setting(doc="the touchdown detectors' thresholds (§4.5, Fig. 36)",
                                           default_factory=TouchdownSettings)
    start_time: float = setting(0.2, "s", "gait mode: the pronk starts this long after the reset", low=0.0,
                                low_open=False, high=10.0)
    gyro: str | None = setting("vg941-3d", "", "the gyro fitted (a Table 4 preset), or none", choices=tuple(PRESETS),
                               optional=True)
    pitch_fusion_time: float | None = setting(None, "s", "closed loop: its pitch estimate corrected toward the "
                                              "accelerometer's gravity with this time constant (the accelerometer "
                                              "then fitted), or none: the gyro alone", optional=True, high=60.0)
    privileged: bool = setting(False, "", "add the body's true state to the observation")
    target_speed: float = setting(0.97, "m/s", "forward speed the progress term rewards up to (Table 6), and the "
                                  "closed loop's command", low=0.0,
                                  low_open=False, high=5.0)
    forward_weight: float = setting(1.0, "1/m", "weight of the forward progress term", low=None)
    energy_weight: float = setting(1e-3, "1/J", "weight of the battery energy term", low=None)
    survive_weight: float = setting(1.0, "1/s", "weight of the survival term", low=None)
    max_tilt: float = setting(FLIP_PITCH, "rad", "a fall: the body tilted past this (pitch, or roll in 3D)",
                              edge="deg", high=math.pi)
    stride_timeout: float = setting(1.0, "s", "gait mode: a stride not ended by a liftoff in this long is a stall",
                                    high=10.0)
    reset_noise_scale: float = setting(math.radians(1.0), "rad", "uniform +- spread of the start's body pitch and "
                                       "each leg's angle (the speed trials')", edge="deg", low=0.0, low_open=False,
                                       high=math.radians(10))

    def loop_settings(self) -> ClosedLoopSettings:
        """The closed loop's settings: ``target_speed`` its command, ``pitch_fusion_time`` its fusion."""
        return ClosedLoopSettings(speed=self.target_speed, pitch_fusion_time=self.pitch_fusion_time)

    def check(self, name: Namer) -> None:
        parse_terrain(self.terrain, name.of("terrain"))
        if self.controller == "closed-loop":
            if self.action_mode != "gait":
                raise InputError(f"{name.of('controller')} = 'closed-loop' runs under gait mode's residual; allowed "
                                 f"with {name.of('action_mode')} = 'gait'")
            if self.gyro != robot_calibration().gyro:
                raise InputError(f"{name.of('controller')} = 'closed-loop' reads the gyro its calibration is of; "
                                 f"allowed with {name.of('gyro')} = {robot_calibration().gyro!r} fitted, not "
                                 f"{self.gyro!r}")
            try:
                ClosedLoopSettings(speed=self.target_speed).validate()
            except InputError as exc:
                raise InputError(f"{name.of('target_speed')} = {self.target_speed:g} m/s is the closed loop's "
                                 f"command: {exc}") from None
            if self.start_time < MIN_REST:
                raise InputError(f"{name.of('start_time')} = {self.start_time:g} s: the closed loop averages its "
                                 f"gyro's bias standing; allowed: {MIN_REST:g} s or more")
        elif self.pitch_fusion_time is not None:
            raise InputError(f"{name.of('pitch_fusion_time')} = {self.pitch_fusion_time:g} s is the closed loop's; "
                             f"allowed with {name.of('controller')} = 'closed-loop', or none")
        pushes = pushes_of(self.pushes, name.of("pushes"), planar=self.model == "sagittal")
        for text, push in zip(self.pushes, pushes):
            if push.time is None:
                raise InputError(f"{name.of('pushes')} {text!r}: @random needs a run's duration, which an episode "
                                 f"has not; allowed: a time in s from the episode's start, J@T[:DIR]")
        for group in GROUPS:
            base = getattr(self.gait, group)
            for sign, side in ((-1.0, "minus"), (1.0, "plus")):
                edge = dataclasses.replace(base, **{v: getattr(base, v) + sign * getattr(self.residual, v)
                                                    for v in GAIT_VALUES})
                try:
                    edge.validate(prefix=f"{name.of('gait')}.{group}.")
                except InputError as exc:
                    raise InputError(f"{name.of('gait')}.{group} {side} {name.of('residual')} leaves the gait's "
                                     f"range: {exc}") from None

    def check_robot(self, params: Any, name: Namer) -> None:
        periods = params.sim.control_rate / self.control_rate
        if abs(periods - round(periods)) > 1e-9:
            raise InputError(f"{name.of('control_rate')} = {self.control_rate:g} Hz must divide the robot's "
                             f"{params.sim.control_rate:g} Hz control loop; allowed: {params.sim.control_rate:g} Hz "
                             f"divided by a whole number (e.g. 100, 200, 500)")


GROUP_TYPES = {"gait": PronkGait, "residual": GaitResidual, "gains": ServoGains, "touchdown": TouchdownSettings}


def env_settings(**arguments: Any) -> EnvSettings:
    """The environment's arguments, checked: one InputError naming an argument that is wrong and what is allowed."""
    groups = {}
    for key, kind in GROUP_TYPES.items():
        if key in arguments:
            value = groups[key] = arguments.pop(key)
            if not isinstance(value, kind):
                raise InputError(f"{key} must be a {kind.__module__}.{kind.__name__}, got {value!r}")
    if isinstance(arguments.get("pushes"), str):
        raise InputError(f"pushes must be a list of pushes (J@T[:DIR] each), got the text {arguments['pushes']!r}")
    return dataclasses.replace(EnvSettings(), **groups).with_changes(arguments)


def gait_values(gait: PronkGait) -> list[float]:
    """Both groups' Table 7 values, front then back, each in ``GAIT_VALUES``' order (the action's)."""
    return [getattr(getattr(gait, group), v) for group in GROUPS for v in GAIT_VALUES]


def residual_limits(residual: GaitResidual) -> list[float]:
    """The residual's limit for each entry of :func:`gait_values`."""
    return [getattr(residual, v) for _ in GROUPS for v in GAIT_VALUES]


__all__ = ["ACTION_MODES", "EnvSettings", "GaitResidual", "env_settings", "gait_values", "residual_limits"]
