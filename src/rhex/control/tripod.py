"""The alternating tripod walk (§1.3, Fig. 3): a Buehler clock per tripod, in anti-phase.

RHex's primary gait (§1.3): legs 1, 3, 5 (left front, left rear, right middle)
and 4, 6, 2 (right front, right rear, left middle) form two tripods whose
stances alternate and, for a duty factor above 0.5, overlap, so that at
least three legs are meant to be down at any time. Each leg follows the Buehler clock of Fig. 3: a slow stance
sweep through ``sweep`` centred on ``offset`` during ``duty`` of the cycle,
then a fast recirculation through the remaining ``2*pi - sweep`` (~300 deg,
§1.4) in the rest of it, turning always forwards (positive hip angle, toe
moving backwards under the hip). The clock is the one of RHexLib's
WalkMachine/CPGProfiler (repository kiik/RHexLib, rhex/WalkMachine.cc and
rhex/Profiler.cc): phase 0.5 is mid-stance, the stance runs over phases
``(1 -+ duty)/2``, and the two tripods are half a cycle apart; without
RHexLib's spline smoothing of the phase corners.

Start and stop are RHexLib's WalkMachine sequence, as a transition table:

    STAND --start--> LIFT --ready--> WALK --stop (at a half cycle)--> LOWER --ready--> STAND

LIFT turns tripod 1-3-5 forwards to point straight up (mid-recirculation,
clock phase 0) and tripod 4-6-2 to ``offset`` (mid-stance) in half a cycle
(RHexLib's ``walk_tripod_time`` is half of ``walk_cpg_period`` in every
speed setting of examples/quickstart/sup.rc). WALK runs the clock. A stop
waits for the next half cycle (one tripod up, the other at mid-stance, as
WalkMachine's NoCommand event); LOWER then brings every leg to straight down
in half a cycle, forwards (or back, if that is less than a quarter turn), and
STAND holds it there. Start and stop times are a
:class:`rhex.control.schedule.Schedule`; the six legs' set-point is one
:class:`rhex.control.servo.ServoGroup`, each leg on its own clock phase.

The hip angle is continuous (not wrapped): each leg tracks the clock's
unwrapped target, a whole turn further every cycle. The servo is the PD of
:mod:`rhex.control.pd` with a back-EMF feed-forward, so the real plant's
torque-speed line (Eq. 9) bounds what the legs can follow. Gaits are checked
against the hips' rated speed (Table 9, 31.76 rad/s; §1.4's "5 rev/s").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rhex.control.interface import N_LEGS, Controller, Sensors
from rhex.control.legs import ALL_LEGS, TRIPOD_A
from rhex.control.schedule import Schedule
from rhex.control.servo import ServoBank, ServoGroup
from rhex.control.state_machine import State, StateMachine
from rhex.errors import InputError
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting

TWO_PI = 2.0 * math.pi
STATES = ("stand", "lift", "walk", "lower")


# The defaults are RHexLib's walk (repository kiik/RHexLib, rhex/WalkMachine.hh: WALK_CPGPERIOD_DFLT 0.53 s,
# WALK_DUTYFACTOR_DFLT 0.6226, WALK_SWEEPANGLE_DFLT 0.6981 rad, WALK_LEGOFFSET_DFLT -0.15 rad; the same
# period, duty and sweep are speed setting 2 of examples/quickstart/sup.rc). RHexLib's forward walk turns the
# legs towards negative angles (rhex/Profiler.cc, forward mode: stance from offset + sweep/2 down to
# offset - sweep/2, recirculation on to -pi + offset), this package's towards positive ones, so its -0.15 rad
# is +0.15 rad here: the mid-stance toe 8.6 deg behind the hip. (RHexWalker.cc applies that offset only with
# its inclination compensation on; examples/*/sup.rc's walk_leg_offset_forward is -0.15 to -0.175 rad.)
@dataclass(frozen=True)
class TripodGait(Settings):
    """Buehler-clock parameters (SI: s, 1, rad; the defaults are RHexLib's walk). ``offset`` is the mid-stance
    hip angle in this package's convention (0 = straight down, positive = toe behind the hip)."""

    period: float = setting(0.53, "s", "clock period (RHexLib's walk_cpg_period)")
    duty: float = setting(0.6226, "", "duty factor, fraction of the cycle in stance (RHexLib's walk_duty_factor)",
                          high=1.0, high_open=True)
    sweep: float = setting(0.6981, "rad", "stance sweep angle (RHexLib's walk_sweep_angle)", edge="deg",
                           high=TWO_PI, high_open=True)
    offset: float = setting(0.15, "rad", "mid-stance hip angle, + = toe behind the hip (RHexLib's walk leg offset "
                            "in this package's sign)", edge="deg", low=-math.pi / 2, high=math.pi / 2, high_open=True)

    @property
    def stance_speed(self) -> float:
        """Hip speed through the stance sweep, rad/s."""
        return self.sweep / (self.duty * self.period)

    @property
    def recirculation_speed(self) -> float:
        """Hip speed through the ``2*pi - sweep`` recirculation, rad/s."""
        return (TWO_PI - self.sweep) / ((1.0 - self.duty) * self.period)

    def check(self, name: Namer) -> None:
        """The stance must stay below the hips: ``|offset| < pi/2 - sweep/2``."""
        reach = math.pi / 2 - self.sweep / 2
        if abs(self.offset) >= reach:
            raise InputError(f"{name.of('offset')} = {name.show('offset', self.offset)} is out of range; allowed "
                             f"for {name.of('sweep')} {name.show('sweep', self.sweep)}: |offset| < "
                             f"{name.show('offset', reach)} (the stance must stay below the hips)")

    def check_speed(self, max_hip_speed: float, name: Namer | None = None) -> None:
        """Raise InputError naming the parameter and its allowed range if the legs cannot follow this gait at
        the hips' rated speed ``max_hip_speed`` (rad/s); ``name`` words the message (default "tripod gait
        period", SI). The ranges of :meth:`validate` are assumed checked."""
        if name is None:
            name = Namer(type(self), False, "tripod gait ")
        shortest = TWO_PI / max_hip_speed
        if self.period < shortest:
            raise InputError(f"{name.of('period')} = {name.show('period', self.period)} is out of range; allowed: "
                             f">= {shortest:.4g} s, one leg turn at the rated hip speed {max_hip_speed:g} rad/s "
                             "(motor.max_hip_speed, Table 9)")
        # The stance sweep must leave a recirculation the hip can turn at its rated speed, and be turnable itself.
        low = max(0.0, TWO_PI - max_hip_speed * (1.0 - self.duty) * self.period)
        high = min(TWO_PI, max_hip_speed * self.duty * self.period)
        allowed = (f"allowed at a period of {name.show('period', self.period)} and duty {self.duty:g}: "
                   f"{name.show('sweep', low)} to {name.show('sweep', high)} (rated hip speed "
                   f"{max_hip_speed:g} rad/s, motor.max_hip_speed, Table 9), and below {name.show('sweep', TWO_PI)}")
        if self.recirculation_speed > max_hip_speed:
            raise InputError(f"{name.of('sweep')} = {name.show('sweep', self.sweep)} needs a recirculation speed of "
                             f"{self.recirculation_speed:.4g} rad/s; {allowed}")
        if self.stance_speed > max_hip_speed:
            raise InputError(f"{name.of('sweep')} = {name.show('sweep', self.sweep)} needs a stance speed of "
                             f"{self.stance_speed:.4g} rad/s; {allowed}")

    def angle(self, clock: np.ndarray) -> np.ndarray:
        """Unwrapped hip angle (rad) at clock phase ``clock`` (cycles, unwrapped; 0.5 = mid-stance)."""
        cycle = np.floor(clock)
        p = clock - cycle
        d, s = self.duty, self.sweep
        x1, x2 = (1.0 - d) / 2, (1.0 + d) / 2
        fly = (TWO_PI - s) / (1.0 - d)
        theta = np.where(p < x1, self.offset - math.pi + fly * p,
                         np.where(p < x2, self.offset - s / 2 + s * (p - x1) / d,
                                  self.offset + s / 2 + fly * (p - x2)))
        return TWO_PI * cycle + theta

    def speed(self, clock: np.ndarray) -> np.ndarray:
        """Hip speed (rad/s) at clock phase ``clock``."""
        p = clock - np.floor(clock)
        stance = (p >= (1.0 - self.duty) / 2) & (p < (1.0 + self.duty) / 2)
        return np.where(stance, self.stance_speed, self.recirculation_speed)


RHEXLIB_GAIT = TripodGait()     # RHexLib's default walk (the comment above TripodGait)


@dataclass(frozen=True)
class WalkGains(Settings):
    """PD gains (chosen, the pronking controller's stance gains): a middle leg carrying half the weight at
    20 deg needs ~1.9 N*m, about 0.3 duty, which kp = 4 /rad reaches at 4 deg of lag."""

    kp: float = setting(4.0, "1/rad", "duty per rad of lag (chosen, above)")
    kd: float = setting(0.06, "s/rad", "duty per rad/s of speed error (chosen)", low=0.0, low_open=False)


class TripodWalk(Controller):
    """Stand, walk the alternating tripod on command, stop back to standing. Sees only ``Sensors``."""

    name = "tripod"
    state_names = STATES

    def __init__(self, params: RobotParams, gait: TripodGait = RHEXLIB_GAIT, *, gains: WalkGains = WalkGains(),
                 start_time: float = 0.2, stop_time: float | None = None):
        super().__init__()
        gait.validate(prefix="tripod gait ")
        gait.check_speed(params.motor.max_hip_speed)
        self.gait = gait
        self.servo = ServoGroup(ALL_LEGS, {"walk": (gains.kp, gains.kd)})   # one set-point, each leg's clock
        self.servos = ServoBank([self.servo], back_emf=params.motor.back_emf_constant)
        self.target, self.target_speed = self.servo.target, self.servo.speed
        self.schedule = Schedule(start_time, stop_time)
        self.transition_time = gait.period / 2
        self.phase0 = np.where(TRIPOD_A, 1.0, 0.5)    # clock phase of each leg when walking starts
        self.base = np.zeros(N_LEGS)                  # each leg's straight-down angle (a whole number of turns)
        self.ramp_from = np.zeros(N_LEGS)
        self.ramp_to = np.zeros(N_LEGS)
        self.time = 0.0
        self.t0 = 0.0
        self.walk_start: float | None = None          # s, when the clock started (None until it has)
        self.half_cycles = 0
        states = [
            State("stand", self.standing, entry=self.settle),
            State("lift", self.ramping, entry=self.begin_lift),
            State("walk", self.walking, entry=self.begin_walk),
            State("lower", self.ramping, entry=self.begin_lower),
        ]
        transitions = [
            ("stand", "start", "lift"),
            ("lift", "ready", "walk"),
            ("walk", "stop", "lower"),
            ("lower", "ready", "stand"),
        ]
        self.machine = StateMachine(states, transitions, "stand")

    def reset(self, sensors: Sensors) -> None:
        self.base = TWO_PI * np.round(sensors.leg_angle / TWO_PI)
        self.servo.set("walk", self.base)

    def step(self, sensors: Sensors) -> np.ndarray:
        self.time = sensors.time
        self.machine.step()
        self.leg_state[:] = self.machine.index
        return self.servos.duty(sensors)

    def settle(self) -> None:
        self.base = TWO_PI * np.round(self.target / TWO_PI)

    def standing(self) -> str | None:
        self.servo.set("walk", self.base)
        return "start" if self.schedule.moving(self.time) else None

    def begin_lift(self) -> None:
        self.start_ramp(self.base + self.gait.angle(self.phase0))

    def begin_lower(self) -> None:
        # Forwards to the next straight-down angle, or back to it if that is less than a quarter turn.
        self.start_ramp(TWO_PI * np.ceil((self.target - math.pi / 2) / TWO_PI))

    def start_ramp(self, end: np.ndarray) -> None:
        self.t0 = self.time
        self.ramp_from = self.target.copy()
        self.ramp_to = end

    def ramping(self) -> str | None:
        """Linear move from ``ramp_from`` to ``ramp_to`` in half a cycle (RHexLib's walk_tripod_time)."""
        u = min((self.time - self.t0) / self.transition_time, 1.0)
        self.servo.set("walk", self.ramp_from + (self.ramp_to - self.ramp_from) * u,
                       (self.ramp_to - self.ramp_from) / self.transition_time if u < 1.0 else 0.0)
        return "ready" if u >= 1.0 else None

    def begin_walk(self) -> None:
        self.t0 = self.time
        self.walk_start = self.time
        self.half_cycles = 0

    def clock(self) -> np.ndarray:
        """Each leg's unwrapped clock phase, cycles."""
        return self.phase0 + (self.time - self.t0) / self.gait.period

    def walking(self) -> str | None:
        phase = self.clock()
        self.servo.set("walk", self.base + self.gait.angle(phase), self.gait.speed(phase))
        half_cycles = int(math.floor(2.0 * (self.time - self.t0) / self.gait.period))
        crossed = half_cycles > self.half_cycles
        self.half_cycles = half_cycles
        return "stop" if crossed and self.schedule.stopping(self.time) else None
