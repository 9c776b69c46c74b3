"""The open-loop pronking controller (§4.5, Fig. 38-39) with the Table 7 gait.

Two leg groups run the same machine, each with its own parameters (§4.6):
the front four legs (1, 2, 4, 5) and the back two (3, 6). A group's stance
starts when any of its legs' touchdown detectors fires (the thesis's "crude
touchdown synchronization") and is clock-based from there:

    STAND --start--> CROUCH --ready--> STANCE_I --split--> STANCE_II --swept--> FLIGHT
    FLIGHT --touchdown--> STANCE_I;   FLIGHT --touchdown, stop requested--> LAND --settled--> STAND
    with ``launch`` (the closed loop's start): CROUCH --ready--> FLIGHT, from a crouch to spring from

Each state has its own action (``_during``): STANCE_I raises ``split`` at alpha * t_swp
(already at theta_dot_2's set-point that period), STANCE_II ``swept`` at
t_swp; each sets its group's legs' servo set-point (legs from :mod:`rhex.control.legs`).
The table (``TRANSITIONS``, with each state's entry and exit actions) is compiled with the
actions, over a leading robot axis, so that one controller drives a batch of robots
(:meth:`PronkController.stack`). Start and stop come from a per-robot schedule
(:class:`rhex.control.schedule.Schedule`); feedback (the ``pitch`` hook, :class:`PronkHook`)
sees each group's phase by name and adjusts its :class:`rhex.control.servo.ServoGroup`.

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
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit

from rhex.control.interface import N_LEGS, Controller, Sensors
from rhex.control.legs import BACK_TWO, FRONT_FOUR, SIDE_SIGN, per_leg
from rhex.control.pd import servo_duty
from rhex.control.rows import RowController, row_view
from rhex.control.schedule import START_TIME, Schedule
from rhex.control.servo import ServoGroup
from rhex.control.stand import HOLD_KD, HOLD_KP
from rhex.control.state_machine import transition_table
from rhex.control.touchdown import ARMED, BLANKED, TouchdownSettings, advance_detectors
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
                                     high=math.radians(45), search=(math.radians(8), math.radians(28)))
    speed_1: float = setting(math.radians(560), "rad/s", "theta_dot_1: first protraction speed (Table 7)",
                             edge="deg/s", high=math.radians(1800), search=(math.radians(300), math.radians(1000)))
    speed_2: float = setting(math.radians(180), "rad/s", "theta_dot_2: second protraction speed (Table 7)",
                             edge="deg/s", high=math.radians(1800), search=(math.radians(60), math.radians(600)))
    split: float = setting(0.33, "1", "alpha: fraction of the sweep time at theta_dot_1 (Table 7)", low=0.0,
                           low_open=False, high=1.0, search=(0.1, 0.9))
    sweep_time: float = setting(0.13, "s", "t_swp: stance sweep time (Table 7)", high=1.0, search=(0.06, 0.2))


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
                               low=0.0, low_open=False, search=(2.0, 7.0))
    stance_kd: float = setting(0.04, "s/rad", "stance damping gain (chosen)", low=0.0, low_open=False,
                               search=(0.01, 0.08))
    flight_kp: float = setting(4.0, "1/rad", "flight gain: retraction and hold at the touchdown angle (chosen)",
                               low=0.0, low_open=False, search=(2.0, 8.0))
    flight_kd: float = setting(0.06, "s/rad", "flight damping gain (chosen)", low=0.0, low_open=False,
                               search=(0.03, 0.12))
    hold_kp: float = setting(HOLD_KP, "1/rad", "standing before and after pronking: the stand controller's gain",
                             low=0.0, low_open=False)
    hold_kd: float = setting(HOLD_KD, "s/rad", "standing damping gain: the stand controller's", low=0.0, low_open=False)
    crouch_time: float = setting(0.4, "s", "time to lower the legs to the crouch (Table 7: the touchdown angles) before "
                                 "the first hop (chosen)")
    land_time: float = setting(0.4, "s", "time holding the legs straight after the last touchdown (chosen)",
                               low=0.0, low_open=False)


class PronkHook(Protocol):
    """Feedback the pronk calls each period at three points (:mod:`rhex.control.pitch_pronk` is one)."""

    def reads(self) -> dict[str, str]:
        """The optional sensors it reads, as :meth:`rhex.control.Controller.reads` names them."""

    def sense(self, sensors: Sensors, schedule: Schedule) -> None:
        """First, before touchdown sensing and the groups' machines."""

    def adjust(self, servo: ServoGroup, phase: str) -> None:
        """After a group's machine stepped: may change its set-point for the period. ``phase`` is the group's
        phase from then on (a value of ``PHASES``)."""

    def duty(self, duty: np.ndarray, sensors: Sensors, stance: np.ndarray) -> np.ndarray:
        """Last, on the servo's duty; ``stance``: the legs whose group is in stance."""


# Fig. 39's machine, run by each leg group: (from, event, to), and each state's entry and exit actions.
TRANSITIONS = (
    ("stand", "start", "crouch"),
    ("crouch", "ready", "stance_1"),
    ("stance_1", "split", "stance_2"),
    ("stance_2", "swept", "flight"),
    ("flight", "touchdown", "stance_1"),
    ("flight", "stop", "land"),
    ("land", "settled", "stand"),
)
EVENTS = ("start", "ready", "split", "swept", "touchdown", "stop", "settled")
ENTRY = {"crouch": "clock", "stance_1": "clock", "land": "clock"}     # clock: the state's time starts
EXIT = {"stance_2": "lift"}              # lift: blank the group's touchdown detectors for the retraction
NEXT = transition_table(STATES, EVENTS, TRANSITIONS)
CLOCKS = np.array([ENTRY.get(s) == "clock" for s in STATES])
LIFTS = np.array([EXIT.get(s) == "lift" for s in STATES])
# The launch start (``launch=``): the crouch is a posture to spring from, and its end is a push straight into
# the flight: the flight's servo swings the legs to their touchdown angles, through the vertical, with the
# robot's weight on them, and the legs' detectors are blanked for that push as for a retraction.
LAUNCH_TRANSITIONS = tuple(("crouch", "ready", "flight") if t == ("crouch", "ready", "stance_1") else t
                           for t in TRANSITIONS)
LAUNCH_EXIT = {**EXIT, "crouch": "lift"}
LAUNCH_NEXT = transition_table(STATES, EVENTS, LAUNCH_TRANSITIONS)
LAUNCH_LIFTS = np.array([LAUNCH_EXIT.get(s) == "lift" for s in STATES])
GAINS = ("stance", "flight", "hold")     # the servo's gains per phase, in ServoGains's order
GROUPS = (FRONT_FOUR, BACK_TWO)
GROUP_LEGS = np.array(GROUPS)
# Per robot, the arrays the machine runs on: every one has the robot axis first (stacked along it).
ROW_ARRAYS = ("state", "t0", "gait", "gains", "start", "stop", "sweep_scale", "target", "speed", "kp", "kd",
              "leg_state", "detector", "timer", "count", "fired", "first", "current", "duty")


class PronkController(RowController):
    """Stand, pronk on command, stop back to standing. Sees only the robot computer's readings.

    Each period: touchdown sensing (Eq. 10's current estimate into the detectors of
    :mod:`rhex.control.touchdown`), each group's machine (``TRANSITIONS``; it sets its legs' servo
    set-point), the PD servo towards the set-points; the optional ``pitch`` hook at its three points. The
    machine is compiled and runs over a robot axis: :meth:`stack` makes one controller of many (their
    gaits, gains and schedules may differ), which is how a batch pronks. One robot's arrays read (6,)."""

    name = "pronk"
    state_names = STATES
    ROW_ARRAYS = ROW_ARRAYS

    def __init__(self, params: RobotParams, front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK, *,
                 gains: ServoGains = ServoGains(), touchdown: TouchdownSettings = TouchdownSettings(),
                 start_time: float = START_TIME, stop_time: float | None = None, airborne: bool = False,
                 launch: tuple[float, float] | None = None, pitch: PronkHook | None = None):
        """``airborne``: start in flight with the legs at their touchdown angles (a drop, Table 8),
        instead of standing. ``launch``: the front and back groups' crouch angles (rad, + toe back) of the
        launch start (``LAUNCH_TRANSITIONS``); None: Table 7's, the crouch to the touchdown angles and the
        first stance from there."""
        super().__init__()
        front.validate(prefix="front.")
        back.validate(prefix="back.")
        gains.validate(prefix="gains.")
        touchdown.validate(prefix="touchdown.")
        self.gains = gains
        self.period = 1.0 / params.sim.control_rate
        self.schedule = Schedule(start_time, stop_time)
        m, dr = params.motor, params.drive
        # (K_s, N, R_a, R_amp): Eq. 10's estimate (rhex.estimation.motor_current); back-EMF volts per hip rad/s
        self.estimator = np.array([m.speed_constant, m.gear_ratio, m.resistance, dr.amplifier_resistance])
        self.back_emf = params.motor.back_emf_constant
        self.pitch = pitch
        t = touchdown
        self.detector_settings = (t.blanking_time, t.low_current, t.settle_time, t.high_current, t.samples)
        if launch is not None and not (len(launch) == 2 and all(math.isfinite(a) and abs(a) <= math.pi / 2
                                                                 for a in launch)):
            raise InputError(f"launch = {launch!r}: the front and back groups' crouch angles, rad; allowed: two "
                             "numbers within +-pi/2")
        self.launch = None if launch is None else tuple(float(a) for a in launch)
        self.machine = (NEXT, CLOCKS, LIFTS) if launch is None else (LAUNCH_NEXT, CLOCKS, LAUNCH_LIFTS)
        self._constants = (self.estimator, *self.detector_settings, self.period, self.back_emf, *self.machine,
                           GROUP_LEGS)
        gait = [[g.touchdown_angle, g.speed_1, g.speed_2, g.split, g.sweep_time] for g in (front, back)]
        crouch = [-g.touchdown_angle for g in (front, back)] if launch is None else list(self.launch)
        self.rows = {
            "state": np.full((1, len(GROUPS)), STATES.index("flight" if airborne else "stand")),
            "t0": np.zeros((1, len(GROUPS))),
            "gait": np.array([gait]),
            "gains": np.array([[getattr(gains, f"{phase}_{k}") for phase in GAINS for k in ("kp", "kd")]
                               + [gains.crouch_time, gains.land_time] + crouch]),
            "start": np.array([start_time]), "stop": np.array([math.inf if stop_time is None else stop_time]),
            "sweep_scale": per_leg(1, 1.0), "target": per_leg(1), "speed": per_leg(1), "kp": per_leg(1),
            "kd": per_leg(1), "leg_state": per_leg(1, 0, np.int64), "detector": per_leg(1, ARMED, np.int64),
            "timer": per_leg(1), "count": per_leg(1, 0, np.int64), "fired": per_leg(1, False, bool),
            "first": per_leg(1, np.nan), "current": per_leg(1), "duty": per_leg(1), **self._own_rows(params)}
        self._steer(0.0)
        self.group_servos = [ServoGroup(legs) for legs in GROUPS]      # what a pitch hook adjusts

    def _own_rows(self, params: RobotParams) -> dict[str, np.ndarray]:
        """A subclass's own per-robot arrays (its ``ROW_ARRAYS`` after the pronk's), made with the pronk's."""
        return {}

    target = row_view("target", "per leg: the servo's target angle, rad")
    speed = row_view("speed", "per leg: the servo's target speed, rad/s")
    kp = row_view("kp", "per leg: the servo's gain, duty/rad")
    kd = row_view("kd", "per leg: the servo's damping gain, duty*s/rad")
    duty = row_view("duty", "per leg: the duty commanded this period")
    first_touchdown = row_view("first", "per leg: its first detected touchdown, s (NaN until then)")

    @property
    def start_time(self) -> float:
        return self.schedule.start_time

    def reads(self) -> dict[str, str]:
        """What its pitch hook reads, if it has one."""
        return {} if self.pitch is None else self.pitch.reads()

    def stacks_with(self, first: RowController) -> bool:
        """Plain pronks (no hook, no turn) with the same plant constants and touchdown thresholds."""
        return (type(self) is PronkController and self.pitch is None and self.turn == 0.0 and first.pitch is None
                and self.same_constants(first))

    def same_constants(self, first: PronkController) -> bool:
        """The compiled step's constants (period, Eq. 10's plant constants, detector thresholds) equal ``first``'s."""
        return (self.period == first.period and np.array_equal(self.estimator, first.estimator)
                and self.back_emf == first.back_emf and self.detector_settings == first.detector_settings
                and (self.launch is None) == (first.launch is None))

    @classmethod
    def stack(cls, controllers: Sequence[Controller]) -> Controller:
        stacked = super().stack(controllers)
        if isinstance(stacked, PronkController):
            stacked.schedule = None            # per robot: the rows' start and stop
        return stacked

    def set_turn(self, turn: float) -> None:
        """Steer (3D model): the left legs' stance sweep is scaled by 1 + turn, the right legs' by
        1 - turn, so a positive turn pushes harder on the left and yaws the robot right; |turn| <= 0.5."""
        if not (math.isfinite(turn) and abs(turn) <= 0.5):
            raise InputError(f"pronking turn = {turn} is out of range; allowed: -0.5 to 0.5")
        self._steer(turn)

    def _steer(self, turn: float) -> None:
        self.turn = turn
        self.rows["sweep_scale"][:] = 1.0 + turn * SIDE_SIGN       # per motor: the stance sweep's scale

    def step(self, sensors: Sensors) -> np.ndarray:
        """Touchdown sensing on the estimated currents, each group's machine (which sets its legs' servo),
        the PD servo towards the set-points; the pitch hook, if any, at its three points. Readings of one
        robot ((6,) arrays) or of this controller's robots ((R, 6))."""
        t = sensors.time
        one, angle, speed, duty, bus = batch_readings(sensors)
        if self.pitch is not None:
            return self._hooked_step(sensors, t, duty, bus, angle, speed)
        out = _period(self.driving, t, duty, bus, angle, speed, *self._constants, *self._arrays)
        if out >= 0:
            self._no_transition(out)
        return self._arrays[-1][0] if one else self._arrays[-1]

    def _hooked_step(self, sensors: Sensors, t: float, duty: np.ndarray, bus: np.ndarray, angle: np.ndarray,
                     speed: np.ndarray) -> np.ndarray:
        """:meth:`step` with the pitch hook (one robot): sense, the machines, each group's adjust, the servo,
        the hook's duty."""
        r, pitch = self.rows, self.pitch
        pitch.sense(sensors, self.schedule)
        _sense(self.driving, t, duty, bus, speed, self.estimator, *self.detector_settings, self.period,
               r["detector"], r["timer"], r["count"], r["fired"], r["first"], r["current"])
        out = _machines(self.driving, t, *self.machine, GROUP_LEGS, r["state"], r["t0"], r["gait"], r["gains"],
                        r["start"], r["stop"], r["sweep_scale"], r["fired"], r["detector"], r["timer"], r["count"],
                        r["target"], r["speed"], r["kp"], r["kd"], r["leg_state"])
        if out >= 0:
            self._no_transition(out)
        setpoint = [r[name][0] for name in ("target", "speed", "kp", "kd")]    # this robot's, per leg
        for g, servo in enumerate(self.group_servos):
            for mine, group in zip(setpoint, (servo.target, servo.speed, servo.kp, servo.kd)):
                group[:] = mine
            pitch.adjust(servo, PHASES[STATES[r["state"][0, g]]])
            for mine, group in zip(setpoint, (servo.target, servo.speed, servo.kp, servo.kd)):
                np.copyto(mine, group, where=servo.legs)
        servo_duty(self.driving, angle, speed, bus, r["target"], r["speed"], r["kp"], r["kd"], self.back_emf,
                   r["duty"])
        stance = np.zeros(N_LEGS, dtype=bool)
        for g, legs in enumerate(GROUPS):
            stance |= legs & (PHASES[STATES[r["state"][0, g]]] == "stance")
        r["duty"][0] = pitch.duty(r["duty"][0].copy(), sensors.row(0) if sensors.leg_angle.ndim == 2 else sensors,
                                  stance)
        return r["duty"][0]

    def _no_transition(self, code: int) -> None:
        state, event = divmod(code, len(EVENTS))
        known = sorted(e for (src, e, _) in TRANSITIONS if src == STATES[state])
        raise RuntimeError(f"state {STATES[state]} raised {EVENTS[event]!r}, which has no transition; "
                           f"its events: {', '.join(known) or 'none'}")


def batch_readings(sensors: Sensors) -> tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Whether the readings are one robot's, and its or the batch's (R, 6) encoder angles and speeds, duties and
    (R,) bus voltages: the compiled steps' shapes."""
    if sensors.leg_angle.ndim == 1:
        return (True, sensors.leg_angle[None], sensors.leg_speed[None], sensors.duty[None],
                np.array([sensors.bus_voltage]))
    return False, sensors.leg_angle, sensors.leg_speed, sensors.duty, sensors.bus_voltage


STAND, CROUCH, STANCE_1, STANCE_2, FLIGHT, LAND = range(len(STATES))
START, READY, SPLIT, SWEPT, TOUCHDOWN_EVENT, STOP, SETTLED = range(len(EVENTS))
STANCE_GAINS, FLIGHT_GAINS, HOLD_GAINS = range(len(GAINS))
NONE = -1


@njit(cache=True, nogil=True)
def _during(state, time, t0, gait, gains, crouch, stopping, moving, touched):  # pragma: no cover - compiled
    """The state's action, one period: (event or NONE, set-point angle rad, speed rad/s, gains, swept angle rad)
    for the group's legs, from its Table 7 ``gait`` (theta_td, theta_dot_1, theta_dot_2, alpha, t_swp) and its
    ``crouch`` angle, rad."""
    td, speed_1, speed_2, split, sweep_time = gait[0], gait[1], gait[2], gait[3], gait[4]
    if state == STAND:                                   # hold straight until the start
        return (START if moving else NONE), 0.0, 0.0, HOLD_GAINS, 0.0
    if state == CROUCH:                                  # lower the legs to the crouch (Table 7: the touchdown angle)
        s = min((time - t0) / gains[6], 1.0)
        return (READY if s >= 1.0 else NONE), crouch * s, 0.0, STANCE_GAINS, 0.0
    tau = time - t0
    t1 = split * sweep_time
    if state == STANCE_1 and tau < t1:                   # phase I at theta_dot_1 (Fig. 38)
        return NONE, -td, speed_1, STANCE_GAINS, speed_1 * tau
    if state == STANCE_1 or state == STANCE_2:           # phase II at theta_dot_2 (at the split already)
        event = SPLIT if state == STANCE_1 else (SWEPT if tau >= sweep_time else NONE)
        return event, -td, speed_2, STANCE_GAINS, speed_1 * t1 + speed_2 * (tau - t1)
    if state == FLIGHT:                                  # hold the touchdown angle until a touchdown
        event = NONE if not touched else (STOP if stopping else TOUCHDOWN_EVENT)
        return event, -td, 0.0, FLIGHT_GAINS, 0.0
    return (SETTLED if tau >= gains[7] else NONE), 0.0, 0.0, HOLD_GAINS, 0.0      # LAND: straight legs a while


@njit(cache=True, nogil=True)
def _machines(robots, time, next_state, clocks, lifts, group_legs, state, t0, gait, gains, start, stop, sweep_scale, fired,
              detector, timer, count, target, speed, kp, kd, leg_state):  # pragma: no cover - compiled
    """Every robot's groups' machines one period: the state's action sets the group's legs' set-point
    (``angle + swept * scale``, ``speed * scale``, the phase's gains); its event takes the transition,
    with the old state's exit and the new one's entry. Returns -1, or state * n_events + event of an event
    with no transition."""
    n_events = next_state.shape[1]
    for r in robots:
        stopping = time >= stop[r]
        moving = time >= start[r] and not stopping
        for g in range(state.shape[1]):
            legs = group_legs[g]
            touched = False
            for i in range(legs.size):
                touched = touched or (legs[i] and fired[r, i])
            s = state[r, g]
            event, angle, rate, phase, swept = _during(s, time, t0[r, g], gait[r, g], gains[r], gains[r, 8 + g],
                                                       stopping, moving, touched)
            for i in range(legs.size):
                if legs[i]:
                    side = sweep_scale[r, i]
                    target[r, i] = angle + swept * side
                    speed[r, i] = rate * side
                    kp[r, i], kd[r, i] = gains[r, 2 * phase], gains[r, 2 * phase + 1]
            if event != NONE:
                new = next_state[s, event]
                if new < 0:
                    return s * n_events + event
                if lifts[s]:
                    for i in range(legs.size):
                        if legs[i]:
                            detector[r, i], timer[r, i], count[r, i] = BLANKED, 0.0, 0
                state[r, g] = new
                if clocks[new]:
                    t0[r, g] = time
            for i in range(legs.size):
                if legs[i]:
                    leg_state[r, i] = state[r, g]
    return -1


@njit(cache=True, nogil=True)
def _sense(robots, time, duty, bus, speed, estimator, blanking_time, low_current, settle_time, high_current, samples,
           period, detector, timer, count, fired, first, current):  # pragma: no cover - compiled
    """Eq. 10's current estimate from each robot's last duty, measured bus voltage and encoder speed
    (rhex.estimation.motor_current), into the detectors; each leg's first touchdown."""
    ks, gear, r_a, r_amp = estimator[0], estimator[1], estimator[2], estimator[3]
    ke = gear / ks
    for r in robots:
        for i in range(duty.shape[1]):
            d = duty[r, i]
            current[r, i] = (d * bus[r] - speed[r, i] * ke) / (r_a + d * d * r_amp)
        advance_detectors(current[r], period, blanking_time, low_current, settle_time, high_current, samples,
                          detector[r], timer[r], count[r], fired[r])
        for i in range(duty.shape[1]):
            if fired[r, i] and np.isnan(first[r, i]):
                first[r, i] = time


@njit(cache=True, nogil=True)
def _period(robots, time, duty, bus, angle, speed, estimator, blanking_time, low_current, settle_time, high_current,
            samples, period, back_emf, next_state, clocks, lifts, group_legs, state, t0, gait, gains, start, stop,
            sweep_scale, target, target_speed, kp, kd, leg_state, detector, timer, count, fired, first,
            current, out):  # pragma: no cover - compiled
    """One period of every robot's pronk without a hook: sense (on the last ``duty``), the machines, the servo
    (into ``out``)."""
    _sense(robots, time, duty, bus, speed, estimator, blanking_time, low_current, settle_time, high_current, samples,
           period, detector, timer, count, fired, first, current)
    code = _machines(robots, time, next_state, clocks, lifts, group_legs, state, t0, gait, gains, start, stop, sweep_scale,
                     fired, detector, timer, count, target, target_speed, kp, kd, leg_state)
    servo_duty(robots, angle, speed, bus, target, target_speed, kp, kd, back_emf, out)
    return code


ROOM_TURN = 0.15      # the room circuit's turns, as set_turn's (chosen: a turn the gait survives)
ROOM_CYCLE = 24.0     # s, its straight-right-straight-left cycle (chosen: two and a half in §3.7's one-minute trial)


class RoomCircuit(PronkController):
    """Pronk around a room (§3.7's attitude trials): a repeating course of straight runs and turns,
    right then left by the same amount, so each cycle ends heading the way it began.

    Schedule per ``ROOM_CYCLE`` s: straight, turn right by ``ROOM_TURN``, straight, turn left by it, each a
    quarter. The README's attitude section gives how far the turns yaw the body."""

    name = "pronk-room"

    def __init__(self, params: RobotParams, **kwargs):
        super().__init__(params, **kwargs)
        self.course, self.cycle = (0.0, ROOM_TURN, 0.0, -ROOM_TURN), ROOM_CYCLE    # per quarter

    def step(self, sensors: Sensors) -> np.ndarray:
        # min: just before the start, -1e-17 % cycle rounds to the cycle itself (a 5th quarter)
        quarter = min(int(((sensors.time - self.start_time) % self.cycle) // (self.cycle / 4)), 3)
        self._steer(self.course[quarter])
        return super().step(sensors)
