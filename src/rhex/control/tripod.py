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
STAND holds it there. Start and stop times are per robot, as a
:class:`rhex.control.schedule.Schedule`'s: the machine and the clock (each leg on its own phase) are
compiled over a leading robot axis, so that one controller drives a batch of robots.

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
from numba import njit

from rhex.control.interface import N_LEGS, Sensors
from rhex.control.legs import TRIPOD_A, per_leg
from rhex.control.pd import servo_duty
from rhex.control.rows import RowController, row_view
from rhex.control.schedule import START_TIME
from rhex.control.state_machine import transition_table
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
    sweep: float = setting(0.6981, "rad", "stance sweep angle (RHexLib's walk_sweep_angle; below half a turn, so "
                           "that the stance stays below the hips)", edge="deg", high=math.pi, high_open=True)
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
        high = min(math.pi, max_hip_speed * self.duty * self.period)
        if low >= high:
            most = 1.0 - math.pi / (max_hip_speed * self.period)
            raise InputError(f"{name.of('duty')} = {self.duty:g} leaves no sweep a recirculation the hips can turn in "
                             f"{(1.0 - self.duty) * self.period:.4g} s at their rated {max_hip_speed:g} rad/s "
                             f"(motor.max_hip_speed, Table 9); allowed at a period of "
                             f"{name.show('period', self.period)}: duty below {most:.4g}")
        allowed = (f"allowed at a period of {name.show('period', self.period)} and duty {self.duty:g}: "
                   f"{name.show('sweep', low)} to {name.show('sweep', high)} (rated hip speed "
                   f"{max_hip_speed:g} rad/s, motor.max_hip_speed, Table 9), and below {name.show('sweep', math.pi)}")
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
    """PD gains (chosen: the pronking controller's kp, and its flight kd): a middle leg carrying half the weight at
    20 deg needs ~1.9 N*m, about 0.3 duty, which kp = 4 /rad reaches at 4 deg of lag."""

    kp: float = setting(4.0, "1/rad", "duty per rad of lag (chosen, above)")
    kd: float = setting(0.06, "s/rad", "duty per rad/s of speed error (chosen)", low=0.0, low_open=False)


# RHexLib's WalkMachine sequence: (from, event, to), and each state's entry action (module docstring).
TRANSITIONS = (
    ("stand", "start", "lift"),
    ("lift", "ready", "walk"),
    ("walk", "stop", "lower"),
    ("lower", "ready", "stand"),
)
EVENTS = ("start", "ready", "stop")
ENTRY = {"stand": "settle", "lift": "begin_lift", "walk": "begin_walk", "lower": "begin_lower"}
NEXT = transition_table(STATES, EVENTS, TRANSITIONS)
PHASE0 = np.where(TRIPOD_A, 1.0, 0.5)          # each leg's clock phase when walking starts
PHASE0.flags.writeable = False
# Per robot, the arrays the machine runs on, robot axis first, in the compiled step's order.
ROW_ARRAYS = ("state", "t0", "gait", "start", "stop", "base", "ramp_from", "ramp_to", "walk_start",
              "half_cycles", "target", "speed", "kp", "kd", "leg_state", "duty")


class TripodWalk(RowController):
    """Stand, walk the alternating tripod on command, stop back to standing. Sees only ``Sensors``.

    The machine (``TRANSITIONS``, ``ENTRY``) and the Buehler clock are compiled over a leading robot axis:
    :meth:`stack` makes one controller of many (their gaits, gains and schedules may differ), which is how
    a batch walks. One robot's arrays read (6,)."""

    name = "tripod"
    state_names = STATES
    ROW_ARRAYS = ROW_ARRAYS

    def __init__(self, params: RobotParams, gait: TripodGait = RHEXLIB_GAIT, *, gains: WalkGains = WalkGains(),
                 start_time: float = START_TIME, stop_time: float | None = None):
        super().__init__()
        gait.validate(prefix="tripod gait ")
        gait.check_speed(params.motor.max_hip_speed)
        self.gait = gait
        self.back_emf = params.motor.back_emf_constant
        self.rows = {
            "state": np.zeros(1, dtype=np.int64), "t0": np.zeros(1),
            "gait": np.array([[gait.period, gait.duty, gait.sweep, gait.offset]]),
            "start": np.array([start_time]), "stop": np.array([math.inf if stop_time is None else stop_time]),
            "base": per_leg(1), "ramp_from": per_leg(1), "ramp_to": per_leg(1), "walk_start": np.full(1, np.nan),
            "half_cycles": np.zeros(1, dtype=np.int64), "target": per_leg(1), "speed": per_leg(1),
            "kp": per_leg(1, gains.kp), "kd": per_leg(1, gains.kd), "leg_state": per_leg(1, 0, np.int64),
            "duty": per_leg(1)}

    target = row_view("target", "per leg: the servo's target angle, rad (unwrapped)")
    target_speed = row_view("speed", "per leg: the servo's target speed, rad/s")
    duty = row_view("duty", "per leg: the duty commanded this period")

    def stacks_with(self, first: RowController) -> bool:
        """Walks on motors of the same back-EMF constant (the servo's feed-forward)."""
        return type(self) is TripodWalk and self.back_emf == first.back_emf

    @property
    def walk_start(self) -> float | None:
        """When the clock started, s (None until it has); one robot's."""
        start = float(self.rows["walk_start"][0])
        return None if math.isnan(start) else start

    def reset(self, sensors: Sensors) -> None:
        """Stand where the legs are: each leg's straight-down angle the nearest whole number of turns."""
        r = self.rows
        angle = sensors.leg_angle.reshape(-1, N_LEGS)
        base = TWO_PI * np.round(angle / TWO_PI)
        for i in self.driving:
            r["base"][i] = r["target"][i] = base[i]
            r["speed"][i] = 0.0

    def step(self, sensors: Sensors) -> np.ndarray:
        t = sensors.time
        one = sensors.leg_angle.ndim == 1
        if one:
            angle, speed, bus = sensors.leg_angle[None], sensors.leg_speed[None], np.array([sensors.bus_voltage])
        else:
            angle, speed, bus = sensors.leg_angle, sensors.leg_speed, sensors.bus_voltage
        _period(self.driving, t, angle, speed, bus, self.back_emf, NEXT, PHASE0, *self._arrays)
        duty = self._arrays[-1]
        return duty[0] if one else duty


STAND, LIFT, WALK, LOWER = range(len(STATES))
START, READY, STOP = range(len(EVENTS))
NONE = -1


@njit(cache=True, nogil=True)
def clock_angle(clock, duty, sweep, offset):  # pragma: no cover - compiled
    """:meth:`TripodGait.angle` of one leg (rad, unwrapped) at clock phase ``clock`` (cycles)."""
    cycle = np.floor(clock)
    p = clock - cycle
    x1, x2 = (1.0 - duty) / 2, (1.0 + duty) / 2
    fly = (TWO_PI - sweep) / (1.0 - duty)
    if p < x1:
        theta = offset - math.pi + fly * p
    elif p < x2:
        theta = offset - sweep / 2 + sweep * (p - x1) / duty
    else:
        theta = offset + sweep / 2 + fly * (p - x2)
    return TWO_PI * cycle + theta


@njit(cache=True, nogil=True)
def clock_speed(clock, period, duty, sweep):  # pragma: no cover - compiled
    """:meth:`TripodGait.speed` of one leg (rad/s) at clock phase ``clock``."""
    p = clock - np.floor(clock)
    if p >= (1.0 - duty) / 2 and p < (1.0 + duty) / 2:
        return sweep / (duty * period)
    return (TWO_PI - sweep) / ((1.0 - duty) * period)


@njit(cache=True, nogil=True)
def _during(r, time, phase0, state, t0, gait, start, stop, base, ramp_from, ramp_to, half_cycles, target,
            speed):  # pragma: no cover - compiled
    """Robot r's state action, one period: the legs' set-point, and the event it raises (or NONE)."""
    period, duty, sweep, offset = gait[r, 0], gait[r, 1], gait[r, 2], gait[r, 3]
    stopping = time >= stop[r]
    s = state[r]
    if s == STAND:                                       # hold straight down until the start
        for i in range(target.shape[1]):
            target[r, i], speed[r, i] = base[r, i], 0.0
        return START if time >= start[r] and not stopping else NONE
    if s == LIFT or s == LOWER:                          # a linear move in half a cycle (walk_tripod_time)
        half = period / 2
        u = min((time - t0[r]) / half, 1.0)
        for i in range(target.shape[1]):
            span = ramp_to[r, i] - ramp_from[r, i]
            target[r, i] = ramp_from[r, i] + span * u
            speed[r, i] = span / half if u < 1.0 else 0.0
        return READY if u >= 1.0 else NONE
    for i in range(target.shape[1]):                     # WALK: the clock
        clock = phase0[i] + (time - t0[r]) / period
        target[r, i] = base[r, i] + clock_angle(clock, duty, sweep, offset)
        speed[r, i] = clock_speed(clock, period, duty, sweep)
    halves = int(np.floor(2.0 * (time - t0[r]) / period))
    crossed = halves > half_cycles[r]
    half_cycles[r] = halves
    return STOP if crossed and stopping else NONE       # a stop waits for the next half cycle


@njit(cache=True, nogil=True)
def _enter(r, new, time, phase0, t0, gait, base, ramp_from, ramp_to, walk_start, half_cycles,
           target):  # pragma: no cover - compiled
    """Robot r's entry action of state ``new`` (``ENTRY``)."""
    duty, sweep, offset = gait[r, 1], gait[r, 2], gait[r, 3]
    if new == STAND:                                     # settle: stand where the legs were lowered to
        for i in range(target.shape[1]):
            base[r, i] = TWO_PI * np.round(target[r, i] / TWO_PI)
        return
    if new == WALK:                                      # begin_walk: the clock starts
        t0[r] = walk_start[r] = time
        half_cycles[r] = 0
        return
    t0[r] = time                                         # begin_lift / begin_lower: a ramp from the set-point
    for i in range(target.shape[1]):
        ramp_from[r, i] = target[r, i]
        if new == LIFT:                                  # tripod 1-3-5 straight up, 4-6-2 at mid-stance
            ramp_to[r, i] = base[r, i] + clock_angle(phase0[i], duty, sweep, offset)
        else:                                            # forwards to straight down, or back within a quarter turn
            ramp_to[r, i] = TWO_PI * np.ceil((target[r, i] - math.pi / 2) / TWO_PI)


@njit(cache=True, nogil=True)
def _period(robots, time, angle, speed, bus, back_emf, next_state, phase0, state, t0, gait, start, stop, base,
            ramp_from, ramp_to, walk_start, half_cycles, target, target_speed, kp, kd, leg_state,
            duty):  # pragma: no cover - compiled
    """One period of every robot's walk: its state's action, the transition its event takes (with the new
    state's entry), then the PD servo (rhex.control.pd) into ``duty``."""
    for r in robots:
        event = _during(r, time, phase0, state, t0, gait, start, stop, base, ramp_from, ramp_to, half_cycles,
                        target, target_speed)
        if event != NONE:
            state[r] = next_state[state[r], event]
            _enter(r, state[r], time, phase0, t0, gait, base, ramp_from, ramp_to, walk_start, half_cycles, target)
        for i in range(leg_state.shape[1]):
            leg_state[r, i] = state[r]
    servo_duty(robots, angle, speed, bus, target, target_speed, kp, kd, back_emf, duty)
