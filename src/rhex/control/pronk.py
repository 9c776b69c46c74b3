"""The open-loop pronking controller (§4.5, Fig. 38-39) with the Table 7 gait.

Two leg groups run the same machine, each with its own parameters (§4.6):
the front four legs (1, 2, 4, 5) and the back two (3, 6). A group's stance
starts when any of its legs' touchdown detectors fires (the thesis's "crude
touchdown synchronization") and is clock-based from there:

    STAND --start--> CROUCH --ready--> STANCE_I --split--> STANCE_II --swept--> FLIGHT
    FLIGHT --touchdown--> STANCE_I;   FLIGHT --touchdown, stop requested--> LAND --settled--> STAND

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

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from rhex.control.interface import Controller, Sensors
from rhex.control.pd import PDServo
from rhex.control.state_machine import State, StateMachine
from rhex.control.touchdown import TouchdownDetector, TouchdownSettings
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.params import RobotParams

FRONT = np.array([True, True, False, True, True, False])   # legs 1, 2, 4, 5
LEFT_SIDE = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])    # legs 1-3 left, 4-6 right
STATES = ("stand", "crouch", "stance_1", "stance_2", "flight", "land")


@dataclass(frozen=True)
class GaitParams:
    """One leg group's Table 7 parameters (SI: rad, rad/s, s)."""

    touchdown_angle: float
    speed_1: float
    speed_2: float
    split: float
    sweep_time: float

    def check(self, group: str) -> None:
        deg = math.degrees
        checks = [
            ("touchdown_angle", deg(self.touchdown_angle), "deg", 0.0 < self.touchdown_angle <= math.radians(45),
             "above 0, at most 45 deg"),
            ("speed_1", deg(self.speed_1), "deg/s", 0.0 < self.speed_1 <= math.radians(1800), "above 0, at most 1800 deg/s"),
            ("speed_2", deg(self.speed_2), "deg/s", 0.0 < self.speed_2 <= math.radians(1800), "above 0, at most 1800 deg/s"),
            ("split", self.split, "", 0.0 <= self.split <= 1.0, "0 to 1"),
            ("sweep_time", self.sweep_time, "s", 0.0 < self.sweep_time <= 1.0, "above 0, at most 1 s"),
        ]
        for name, shown, unit, ok, allowed in checks:
            if not (math.isfinite(shown) and ok):
                raise InputError(f"{group} gait {name} = {shown:g} {unit} is out of range; allowed: {allowed}".replace("  ", " "))


# Table 7 (speed trials on linoleum)
TABLE7_FRONT = GaitParams(math.radians(18), math.radians(560), math.radians(180), 0.33, 0.13)
TABLE7_BACK = GaitParams(math.radians(15), math.radians(480), math.radians(180), 0.33, 0.13)


@dataclass(frozen=True)
class ServoGains:
    """PD gains (duty/rad, duty*s/rad) per phase (§4.5): flight gains retract fast and let the current settle."""

    stance_kp: float = 4.0       # tracks the two-speed sweep (see the module docstring)
    stance_kd: float = 0.04
    flight_kp: float = 4.0       # retraction and hold at the touchdown angle
    flight_kd: float = 0.06
    hold_kp: float = 3.0         # standing before and after pronking: the stand controller's gains
    hold_kd: float = 0.05
    crouch_time: float = 0.4     # s to lower the legs to the touchdown angle before the first hop
    land_time: float = 0.4       # s holding legs straight after the last touchdown

    def __post_init__(self) -> None:
        values = dataclasses.astuple(self)
        if not (all(math.isfinite(v) and v >= 0.0 for v in values) and self.crouch_time > 0.0):
            raise InputError(f"servo gains {self} are out of range; allowed: finite gains >= 0, crouch_time > 0 s, "
                             "land_time >= 0 s")


class PronkController(Controller):
    """Stand, pronk on command, stop back to standing. Sees only the robot computer's readings."""

    name = "pronk"
    state_names = STATES

    def __init__(self, params: RobotParams, front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK, *,
                 gains: ServoGains = ServoGains(), touchdown: TouchdownSettings = TouchdownSettings(),
                 start_time: float = 0.2, stop_time: float | None = None, airborne: bool = False):
        """``airborne``: start in flight with the legs at their touchdown angles (a drop, Table 8),
        instead of standing."""
        super().__init__()
        front.check("front")
        back.check("back")
        self.gains = gains
        self.estimator = MotorCurrentEstimator(params)
        self.period = 1.0 / params.sim.control_rate
        self.detector = TouchdownDetector(touchdown, self.period)
        self.start_time = start_time
        self.stop_time = stop_time
        self.target = np.zeros(6)
        self.target_speed = np.zeros(6)
        self.kp = np.full(6, gains.stance_kp, dtype=float)   # per leg, set by the groups' states (a view the servo shares)
        self.kd = np.full(6, gains.stance_kd, dtype=float)
        self.servo = PDServo(self.kp, self.kd, back_emf=params.motor.back_emf_constant)
        self.touched = np.zeros(6, dtype=bool)
        self.time = 0.0
        self._steer(0.0)
        initial = "flight" if airborne else "stand"
        self.groups = [_Group(self, FRONT, front, initial), _Group(self, ~FRONT, back, initial)]

    def set_turn(self, turn: float) -> None:
        """Steer (3D model): the left legs' stance sweep is scaled by 1 + turn, the right legs' by
        1 - turn, so a positive turn pushes harder on the left and yaws the robot right; |turn| <= 0.5."""
        if not (math.isfinite(turn) and abs(turn) <= 0.5):
            raise InputError(f"pronking turn = {turn} is out of range; allowed: -0.5 to 0.5")
        self._steer(turn)

    def _steer(self, turn: float) -> None:
        self.turn = turn
        self.sweep_scale = 1.0 + turn * LEFT_SIDE      # per motor: the stance sweep's scale

    def step(self, sensors: Sensors) -> np.ndarray:
        self.run_machines(sensors)
        return self.servo_duty(sensors)

    def run_machines(self, sensors: Sensors) -> None:
        """Touchdown detection on the estimated currents, then each group's state machine (which sets
        the servo targets and gains)."""
        self.time = sensors.time
        current = self.estimator(sensors.duty, sensors.bus_voltage, sensors.leg_speed)
        self.touched = self.detector.update(current)
        for group in self.groups:
            group.machine.step()
            self.leg_state[group.index] = group.machine.index

    def stopping(self) -> bool:
        """A stop was requested and its time has come."""
        return self.stop_time is not None and self.time >= self.stop_time

    def servo_duty(self, sensors: Sensors) -> np.ndarray:
        """The PD servo with back-EMF feed-forward towards the current targets, saturated at +-1."""
        return self.servo(sensors.leg_angle, sensors.leg_speed, self.target, self.target_speed, sensors.bus_voltage)


class _Group:
    """One leg group's machine (Fig. 39); it writes its legs' servo targets and gains into the controller."""

    def __init__(self, ctl: PronkController, legs: np.ndarray, gait: GaitParams, initial: str):
        self.ctl, self.legs, self.gait = ctl, legs, gait
        self.index = np.flatnonzero(legs)           # the group's legs (motor indices)
        g = ctl.gains
        self.phase_gains = {phase: (getattr(g, f"{phase}_kp"), getattr(g, f"{phase}_kd"))
                            for phase in ("stance", "flight", "hold")}
        self.t0 = 0.0
        states = [
            State("stand", self.hold_straight),
            State("crouch", self.crouching, entry=self.clock),
            State("stance_1", self.sweeping, entry=self.clock),
            State("stance_2", self.sweeping, exit=self.lift),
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

    def clock(self) -> None:
        self.t0 = self.ctl.time

    def lift(self) -> None:
        """Liftoff, at the end of the sweep: blank the group's detectors for the retraction (a run that
        starts airborne has no retraction, and its detectors stay armed)."""
        self.ctl.detector.liftoff(self.legs)

    def servo(self, angle: float, speed: float, phase: str, swept: float = 0.0) -> None:
        """Servo the group's legs to ``angle`` + ``swept`` (rad) at ``speed`` (rad/s) with the gains of
        ``phase`` (stance, flight or hold); the stance sweep and its speed are scaled per side by the turn."""
        c, legs = self.ctl, self.index
        side = c.sweep_scale[legs]
        c.target[legs] = angle + swept * side
        c.target_speed[legs] = speed * side
        c.kp[legs], c.kd[legs] = self.phase_gains[phase]

    def hold_straight(self) -> str | None:
        self.servo(0.0, 0.0, "hold")
        c = self.ctl
        return "start" if c.time >= c.start_time and not c.stopping() else None

    def crouching(self) -> str | None:
        s = min((self.ctl.time - self.t0) / self.ctl.gains.crouch_time, 1.0)
        self.servo(-self.gait.touchdown_angle * s, 0.0, "stance")
        return "ready" if s >= 1.0 else None

    def sweeping(self) -> str | None:
        g = self.gait
        tau = self.ctl.time - self.t0
        t1 = g.split * g.sweep_time
        if tau < t1:
            self.servo(-g.touchdown_angle, g.speed_1, "stance", swept=g.speed_1 * tau)
            return None
        self.servo(-g.touchdown_angle, g.speed_2, "stance", swept=g.speed_1 * t1 + g.speed_2 * (tau - t1))
        if self.machine.state.name == "stance_1":
            return "split"
        return "swept" if tau >= g.sweep_time else None

    def flying(self) -> str | None:
        self.servo(-self.gait.touchdown_angle, 0.0, "flight")
        if self.ctl.touched[self.index].any():
            return "stop" if self.ctl.stopping() else "touchdown"
        return None

    def landing(self) -> str | None:
        self.servo(0.0, 0.0, "hold")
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
        quarter = int(((sensors.time - self.start_time) % self.cycle) // (self.cycle / 4))
        self._steer(self.course[quarter])
        return super().step(sensors)
