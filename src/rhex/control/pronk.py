"""The open-loop pronking controller (§4.5, Fig. 38-39) with the Table 7 gait.

Two leg groups run the same machine, each with its own parameters (§4.6):
the front four legs (1, 2, 4, 5) and the back two (3, 6). A group's stance
starts when any of its legs' touchdown detectors fires (the thesis's "crude
touchdown synchronization") and is clock-based from there:

    STAND --start--> CROUCH --ready--> STANCE_I --split--> STANCE_II --swept--> FLIGHT
    FLIGHT --touchdown--> STANCE_I;   FLIGHT --touchdown, stop requested--> LAND --settled--> STAND

Each state has its own action: STANCE_I raises ``split`` at alpha * t_swp
(already at theta_dot_2's set-point that period), STANCE_II ``swept`` at
t_swp. A group sets its legs' set-point on its own
:class:`rhex.control.servo.ServoGroup` (legs from :mod:`rhex.control.legs`);
start and stop come from a :class:`rhex.control.schedule.Schedule`; feedback
(the ``pitch`` hook, :class:`PronkHook`) sees each group's phase by name.

How Table 7 is read (hip angle from straight down, positive = toe moving back):
* theta_td: touchdown angle; flight retracts the legs to -theta_td (toe ahead of the hip);
* theta_dot_1, theta_dot_2: the two protraction speeds of stance (Fig. 38), deg/s;
* alpha: the fraction of the sweep time spent at theta_dot_1;
* t_swp: the stance sweep time, s; the back legs' alpha cell is blank and their
  t_swp cell reads "0" in the text we have (likely a conversion artefact): both
  are read as "same as the front", since a zero sweep time would be no stance.
  Check of this reading: Fig. 37's protraction lasts 10.13-10.26 s = 0.13 s, and
  the sweep 0.33*0.13 s at 560 deg/s + 0.67*0.13 s at 180 deg/s = 39.7 deg is
  about 2*theta_td (Eq. 21) from -18 deg; back legs 36.3 deg from -15 deg.

Servo gains (ServoGains defaults; the thesis gives none). Stance kp = 4 /rad,
kd = 0.04: the legs track the two-speed sweep, and on the four-bar legs
(``params.LEG_SETS``) the hips' push loads the tilted springs. Flight kp = 4,
kd = 0.06: the retraction settles at the touchdown angle before the next
landing and its current settles for the detector. The neighbourhood holds:
stance kp 3.5-4.5, kd 0.03-0.05, flight kp 3-5, kd 0.05-0.08 and spring tilt
0.55-0.65 rad each give 20-25 of 25 speed trials.

On the radial legs of Table 9 as read (16.28 N*s/m per leg) this plant does
not pronk with Table 7 at any gains tried: a stance gives back at most ~0.6 of
its vertical speed and the sweep holds ~0.8 m/s (:mod:`rhex.experiments.return_map`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rhex.control.interface import N_LEGS, Controller, Sensors
from rhex.control.legs import BACK_TWO, FRONT_FOUR, SIDE_SIGN
from rhex.control.schedule import Schedule
from rhex.control.servo import ServoBank, ServoGroup
from rhex.control.state_machine import State, StateMachine
from rhex.control.touchdown import TouchdownSensing, TouchdownSettings
from rhex.errors import InputError
from rhex.params import RobotParams
from rhex.settings import Settings, setting

STATES = ("stand", "crouch", "stance_1", "stance_2", "flight", "land")
PHASES = {"stand": "stand", "crouch": "crouch", "stance_1": "stance", "stance_2": "stance", "flight": "flight",
          "land": "land"}           # each state's phase, for feedback that acts in a phase (§5.5)


@dataclass(frozen=True)
class GaitParams(Settings):
    """One leg group's Table 7 parameters (SI: rad, rad/s, s; degrees at the edges). Defaults: Table 7's
    front group."""

    touchdown_angle: float = setting(math.radians(18), "rad", "theta_td: touchdown angle (Table 7)", edge="deg",
                                     high=math.radians(45))
    speed_1: float = setting(math.radians(560), "rad/s", "theta_dot_1: first protraction speed (Table 7)",
                             edge="deg/s", high=math.radians(1800))
    speed_2: float = setting(math.radians(180), "rad/s", "theta_dot_2: second protraction speed (Table 7)",
                             edge="deg/s", high=math.radians(1800))
    split: float = setting(0.33, "1", "alpha: fraction of the sweep time at theta_dot_1 (Table 7)", low=0.0,
                           low_open=False, high=1.0)
    sweep_time: float = setting(0.13, "s", "t_swp: stance sweep time (Table 7)", high=1.0)


# Table 7 (speed trials on linoleum)
TABLE7_FRONT = GaitParams()
TABLE7_BACK = GaitParams(touchdown_angle=math.radians(15), speed_1=math.radians(480))


@dataclass(frozen=True)
class PronkGait(Settings):
    """Both leg groups' Table 7 parameters (§4.6): the front four legs (1, 2, 4, 5) and the back two (3, 6)."""

    front: GaitParams = setting(doc="the front group (Table 7)", default_factory=lambda: TABLE7_FRONT)
    back: GaitParams = setting(doc="the back group (Table 7)", default_factory=lambda: TABLE7_BACK)


@dataclass(frozen=True)
class ServoGains(Settings):
    """PD gains (duty/rad, duty*s/rad) per phase (§4.5): flight gains retract fast and let the current settle."""

    stance_kp: float = setting(4.0, "1/rad", "stance gain: tracks the two-speed sweep (chosen, module docstring)",
                               low=0.0, low_open=False)
    stance_kd: float = setting(0.04, "s/rad", "stance damping gain (chosen)", low=0.0, low_open=False)
    flight_kp: float = setting(4.0, "1/rad", "flight gain: retraction and hold at the touchdown angle (chosen)",
                               low=0.0, low_open=False)
    flight_kd: float = setting(0.06, "s/rad", "flight damping gain (chosen)", low=0.0, low_open=False)
    hold_kp: float = setting(3.0, "1/rad", "standing before and after pronking: the stand controller's gain",
                             low=0.0, low_open=False)
    hold_kd: float = setting(0.05, "s/rad", "standing damping gain", low=0.0, low_open=False)
    crouch_time: float = setting(0.4, "s", "time to lower the legs to the touchdown angle before the first hop (chosen)")
    land_time: float = setting(0.4, "s", "time holding the legs straight after the last touchdown (chosen)",
                               low=0.0, low_open=False)


class PronkHook(Protocol):
    """Feedback the pronk calls each period at three points (:mod:`rhex.control.pitch_pronk` is one)."""

    def sense(self, sensors: Sensors, schedule: Schedule) -> None:
        """First, before touchdown sensing and the groups' machines."""

    def adjust(self, servo: ServoGroup, phase: str) -> None:
        """After a group's machine stepped: may change its set-point for the period. ``phase`` is the group's
        phase from then on (a value of ``PHASES``)."""

    def duty(self, duty: np.ndarray, sensors: Sensors, stance: np.ndarray) -> np.ndarray:
        """Last, on the servo's duty; ``stance``: the legs whose group is in stance."""


class PronkController(Controller):
    """Stand, pronk on command, stop back to standing. Sees only the robot computer's readings.

    Assembled from the shared parts: a :class:`Schedule`, one :class:`TouchdownSensing`, a
    :class:`ServoGroup` per leg group gathered by a :class:`ServoBank`, and an optional ``pitch`` hook."""

    name = "pronk"
    state_names = STATES

    def __init__(self, params: RobotParams, front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK, *,
                 gains: ServoGains = ServoGains(), touchdown: TouchdownSettings = TouchdownSettings(),
                 start_time: float = 0.2, stop_time: float | None = None, airborne: bool = False,
                 pitch: PronkHook | None = None):
        """``airborne``: start in flight with the legs at their touchdown angles (a drop, Table 8),
        instead of standing."""
        super().__init__()
        front.validate(prefix="front.")
        back.validate(prefix="back.")
        gains.validate(prefix="gains.")
        self.gains = gains
        self.period = 1.0 / params.sim.control_rate
        self.schedule = Schedule(start_time, stop_time)
        self.touchdown = TouchdownSensing(params, touchdown)
        self.touched = np.zeros(N_LEGS, dtype=bool)
        self.pitch = pitch
        self.time = 0.0
        self._steer(0.0)
        initial = "flight" if airborne else "stand"
        self.groups = [LegGroup(self, FRONT_FOUR, front, initial), LegGroup(self, BACK_TWO, back, initial)]
        self.servos = ServoBank([g.servo for g in self.groups], back_emf=params.motor.back_emf_constant)
        self.target, self.kp, self.kd = self.servos.target, self.servos.kp, self.servos.kd   # per leg, gathered

    @property
    def start_time(self) -> float:
        return self.schedule.start_time

    def set_turn(self, turn: float) -> None:
        """Steer (3D model): the left legs' stance sweep is scaled by 1 + turn, the right legs' by
        1 - turn, so a positive turn pushes harder on the left and yaws the robot right; |turn| <= 0.5."""
        if not (math.isfinite(turn) and abs(turn) <= 0.5):
            raise InputError(f"pronking turn = {turn} is out of range; allowed: -0.5 to 0.5")
        self._steer(turn)

    def _steer(self, turn: float) -> None:
        self.turn = turn
        self.sweep_scale = 1.0 + turn * SIDE_SIGN       # per motor: the stance sweep's scale

    def step(self, sensors: Sensors) -> np.ndarray:
        """Touchdown sensing on the estimated currents, each group's machine (which sets its servo), the
        PD servo towards the groups' set-points; the pitch hook, if any, at its three points."""
        self.time = sensors.time
        pitch = self.pitch
        if pitch is not None:
            pitch.sense(sensors, self.schedule)
        self.touched = self.touchdown.update(sensors)
        for group in self.groups:
            group.machine.step()
            if pitch is not None:
                pitch.adjust(group.servo, group.phase)
            np.copyto(self.leg_state, group.machine.index, where=group.legs)
        duty = self.servos.duty(sensors)
        if pitch is None:
            return duty
        stance = np.zeros(N_LEGS, dtype=bool)
        for group in self.groups:
            stance |= group.legs & (group.phase == "stance")
        return pitch.duty(duty, sensors, stance)


class LegGroup:
    """One leg group's machine (Fig. 39), servoing the group's legs through its own :class:`ServoGroup`."""

    def __init__(self, ctl: PronkController, legs: np.ndarray, gait: GaitParams, initial: str):
        self.ctl, self.legs, self.gait = ctl, legs, gait
        g = ctl.gains
        self.servo = ServoGroup(legs, {phase: (getattr(g, f"{phase}_kp"), getattr(g, f"{phase}_kd"))
                                       for phase in ("stance", "flight", "hold")})
        self.t0 = 0.0
        states = [                                  # in the order of STATES (the log's codes)
            State("stand", self.hold_straight),
            State("crouch", self.crouching, entry=self.clock),
            State("stance_1", self.first_sweep, entry=self.clock),
            State("stance_2", self.second_sweep, exit=self.lift),
            State("flight", self.flying),
            State("land", self.landing, entry=self.clock),
        ]
        transitions = [
            ("stand", "start", "crouch"),
            ("crouch", "ready", "stance_1"),
            ("stance_1", "split", "stance_2"),
            ("stance_2", "swept", "flight"),
            ("flight", "touchdown", "stance_1"),
            ("flight", "stop", "land"),
            ("land", "settled", "stand"),
        ]
        self.machine = StateMachine(states, transitions, initial)

    @property
    def phase(self) -> str:
        """The group's phase (``PHASES``): stance for either sweep."""
        return PHASES[self.machine.state.name]

    def clock(self) -> None:
        self.t0 = self.ctl.time

    def lift(self) -> None:
        """Liftoff, at the end of the sweep: blank the group's detectors for the retraction (a run that
        starts airborne has no retraction, and its detectors stay armed)."""
        self.ctl.touchdown.liftoff(self.legs)

    def servo_to(self, angle: float, speed: float, phase: str, swept: float = 0.0) -> None:
        """Servo the group's legs to ``angle`` + ``swept`` (rad) at ``speed`` (rad/s) with the gains of
        ``phase`` (stance, flight or hold); the stance sweep and its speed are scaled per side by the turn."""
        side = self.ctl.sweep_scale
        self.servo.set(phase, angle + swept * side, speed * side)

    def hold_straight(self) -> str | None:
        self.servo_to(0.0, 0.0, "hold")
        return "start" if self.ctl.schedule.moving(self.ctl.time) else None

    def crouching(self) -> str | None:
        s = min((self.ctl.time - self.t0) / self.ctl.gains.crouch_time, 1.0)
        self.servo_to(-self.gait.touchdown_angle * s, 0.0, "stance")
        return "ready" if s >= 1.0 else None

    def first_sweep(self) -> str | None:
        """Phase I at theta_dot_1 (Fig. 38); at the split, this period already at phase II's set-point."""
        g = self.gait
        tau = self.ctl.time - self.t0
        if tau < g.split * g.sweep_time:
            self.servo_to(-g.touchdown_angle, g.speed_1, "stance", swept=g.speed_1 * tau)
            return None
        self._second_speed(tau)
        return "split"

    def second_sweep(self) -> str | None:
        """Phase II at theta_dot_2, to the end of the sweep time."""
        tau = self.ctl.time - self.t0
        self._second_speed(tau)
        return "swept" if tau >= self.gait.sweep_time else None

    def _second_speed(self, tau: float) -> None:
        g = self.gait
        t1 = g.split * g.sweep_time
        self.servo_to(-g.touchdown_angle, g.speed_2, "stance", swept=g.speed_1 * t1 + g.speed_2 * (tau - t1))

    def flying(self) -> str | None:
        self.servo_to(-self.gait.touchdown_angle, 0.0, "flight")
        if (self.ctl.touched & self.legs).any():
            return "stop" if self.ctl.schedule.stopping(self.ctl.time) else "touchdown"
        return None

    def landing(self) -> str | None:
        self.servo_to(0.0, 0.0, "hold")
        return "settled" if self.ctl.time - self.t0 >= self.ctl.gains.land_time else None


class RoomCircuit(PronkController):
    """Pronk around a room (§3.7's attitude trials): a repeating course of straight runs and turns,
    right then left by the same amount, so each cycle ends heading the way it began.

    Schedule per ``cycle`` s: straight, turn right, straight, turn left, each a quarter. With the
    default turn of 0.15 the 3D model on the four-bar legs yaws about 1.5 deg/s while turning
    (measured), so each turn is about 9 deg; the turns disturb the gait (23 toe stubs in 48 s,
    against one in a straight run)."""

    name = "pronk-room"

    def __init__(self, params: RobotParams, *, turn: float = 0.15, cycle: float = 24.0, **kwargs):
        super().__init__(params, **kwargs)
        if not (math.isfinite(cycle) and cycle > 0):
            raise InputError(f"room circuit cycle = {cycle} s is out of range; allowed: > 0 s")
        self.set_turn(turn)                      # checks the course's turn
        self.course, self.cycle = (0.0, turn, 0.0, -turn), cycle    # per quarter
        self.set_turn(0.0)

    def step(self, sensors: Sensors) -> np.ndarray:
        # min: just before the start, -1e-17 % cycle rounds to the cycle itself (a 5th quarter)
        quarter = min(int(((sensors.time - self.start_time) % self.cycle) // (self.cycle / 4)), 3)
        self._steer(self.course[quarter])
        return super().step(sensors)
