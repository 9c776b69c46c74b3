"""A closed-loop pronk on the robot's own sensors (the thesis's future work, §4.8 and ch. 6).

It runs the Table 7 pronk's machine (:mod:`rhex.control.pronk`, Fig. 39) and wraps it in feedback
that reads only what the robot's computer has: encoders, the measured bus voltage, its own duties,
Eq. 10's current estimate with the touchdown detectors, and the VG941-3D gyro (§3.5, with its
latency; the runner fits it with ``gyro=``).

Estimates (per robot, compiled over the batch):

* gyro bias: the mean reading over the standing before the gait starts (§3.3's average at rest);
* pitch p (+ nose down) and pitch rate q: the bias-free y rate, integrated from the level stand
  (to second order the quaternion's pitch, :mod:`rhex.control.pitch_pronk`); yaw rate: the z rate;
* forward speed, from the stance kinematics of the front group (ch. 6's "virtual sensor"): its
  legs are at rest length at touchdown and at liftoff, so the hip moved
  L (sin(theta_lo + p_lo) - sin(theta_td + p_td)) over the stance (L: Table 9's leg length, theta
  the mean encoder angle of the group), divided by the stance's time; low-passed over strides;
* flight time: from a group's liftoff (its sweep's end) to its detected touchdown.

Feedback, each once per stride at the front group's liftoff:

* speed toward ``speed`` (m/s): a PI law on phase I's protraction speed theta_dot_1 of both groups
  (Table 7's value times a scale). The raw kinematic estimate reads low (the sweep's end is not the
  liftoff, the detected touchdown comes late); ``SPEED_CALIBRATION`` is the model's ratio of the true
  stride speed to it about Table 7, and the filtered estimate still scatters by some 15 % a stride, so
  the law is mostly integral: ``speed_ki`` = 0.05 per m/s per stride, ``speed_kp`` = 0.2 per m/s
  (a tenth to a fifth of the deadbeat gain: +-10 % of theta_dot_1 moves the mean speed by +-0.11 m/s
  on the model, 1.1 m/s per unit of scale). The scale is held to ``SCALE_RANGE``: at 0.8 and below the
  stance no longer returns the hop's energy (no flights), at 1.2 the hops outgrow the retraction and
  toes stub (both measured about Table 7);
* heading (3D): the commanded heading advances at ``yaw_rate`` (rad/s, + to the left) until it has
  turned ``turn_angle``; the turn (the pronk's left/right sweep scale,
  :meth:`rhex.control.pronk.PronkController.set_turn`) is the feed-forward ``yaw_rate / YAW_PER_TURN``
  (the model's turn sensitivity) plus ``heading_gain`` times the heading error (the gyro's z rate
  integrated), within ``MAX_TURN``.

Safety, each period:

* a flight that outlasts ``flight_timeout`` is ended as a touchdown: on low-friction ground the
  legs can land so softly that the detector never fires and the open-loop machine waits in flight
  for ever, standing (measured on tile).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from rhex.control.interface import Sensors
from rhex.control.legs import SIDE_SIGN
from rhex.control.pd import servo_duty
from rhex.control.pronk import (FLIGHT, STANCE_1, STANCE_2, TABLE7_BACK, TABLE7_FRONT, GaitParams,
                                PronkController, _machines, _sense)
from rhex.errors import InputError
from rhex.params import RobotParams
from rhex.settings import Settings, setting

SCALE_RANGE = (0.85, 1.15)        # of Table 7's theta_dot_1: where the gait still hops and clears (module docstring)
SPEED_CALIBRATION = 1.48          # true stride speed / the stance kinematics' raw estimate (measured about Table 7)
YAW_PER_TURN = 0.19               # rad/s of yaw per unit of turn (measured on the 3D model: +-0.5 -> +-5.6 deg/s)
MAX_TURN = 0.2                    # of the pronk's steering range (0.5): larger turns stub the toes (measured)
MIN_REST = 0.1                    # s of standing the gyro bias needs at least


@dataclass(frozen=True)
class ClosedLoopSettings(Settings):
    """The closed loop's commands and gains (module docstring: where each comes from)."""

    speed: float = setting(1.0, "m/s", "commanded forward speed", low=0.0, high=2.0)
    yaw_rate: float = setting(0.0, "rad/s", "commanded yaw rate, + to the left (3D model)", edge="deg/s",
                              low=-math.radians(90), low_open=False, high=math.radians(90))
    turn_angle: float | None = setting(None, "rad", "turn by this much at the commanded yaw rate, then go straight "
                                       "(the heading integrated from the gyro's z rate)", edge="deg", optional=True,
                                       low=-math.pi, high=math.pi)
    speed_kp: float = setting(0.2, "s/m", "speed gain on theta_dot_1's scale (module docstring)", low=0.0,
                              low_open=False)
    speed_ki: float = setting(0.05, "s/m", "speed integral gain, per stride (module docstring)", low=0.0,
                              low_open=False)
    speed_filter: float = setting(0.3, "1", "weight of the newest stance in the speed estimate", high=1.0)
    heading_gain: float = setting(1.0 / (10.0 * YAW_PER_TURN), "1/rad", "turn per radian of heading error: an error "
                                  "decays over 10 s through the model's turn sensitivity", low=0.0, low_open=False)
    flight_timeout: float = setting(0.3, "s", "a flight this long ends as a touchdown (twice the longest steady "
                                    "flight, ~150 ms on tile)", high=2.0)


# Per robot, the closed loop's own arrays (robot axis first), after the pronk's.
LOOP_ARRAYS = ("command", "loop_gains", "base_speed", "bias", "rest", "estimate", "group_times", "turn")


class ClosedLoopPronk(PronkController):
    """The Table 7 pronk's machine under speed and yaw-rate feedback on its own sensors (module docstring).
    Needs ``Sensors.gyro``. Vectorised like the pronk: :meth:`stack` makes one controller of many."""

    name = "pronk-closed-loop"
    ROW_ARRAYS = PronkController.ROW_ARRAYS + LOOP_ARRAYS

    def __init__(self, params: RobotParams, settings: ClosedLoopSettings = ClosedLoopSettings(), *,
                 front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK, start_time: float = 0.2,
                 **kwargs):
        if "pitch" in kwargs:
            raise InputError("the closed-loop pronk takes no pitch hook")
        if start_time < MIN_REST:
            raise InputError(f"the closed-loop pronk must start at least {MIN_REST:g} s after the run (its gyro "
                             f"bias is averaged over the standing before, §3.3); got start_time = {start_time:g} s")
        settings.validate(prefix="closed_loop.")
        self.settings, self.front, self.back = settings, front, back
        super().__init__(params, front, back, start_time=start_time, **kwargs)

    def _own_rows(self, params: RobotParams) -> dict[str, np.ndarray]:
        s = self.settings
        return {
            # speed m/s, yaw rate rad/s, turn angle rad (inf: none)
            "command": np.array([[s.speed, s.yaw_rate, math.inf if s.turn_angle is None else s.turn_angle]]),
            "loop_gains": np.array([[s.speed_kp, s.speed_ki, s.speed_filter, s.heading_gain, 0.0, s.flight_timeout,
                                     params.leg.length, SPEED_CALIBRATION]]),
            "base_speed": np.array([[g.speed_1 for g in (self.front, self.back)]]),
            "bias": np.zeros((1, 3)),
            "rest": np.zeros((1, 4)),                # gyro sum (3) and samples, standing
            # pitch rad, pitch rate rad/s, yaw rate rad/s, speed m/s (NaN: none yet), speed integral, the commanded
            # heading rad, heading rad
            "estimate": np.array([[0.0, 0.0, 0.0, np.nan, 0.0, 0.0, 0.0]]),
            # per group: liftoff s, touchdown s, world leg angle at touchdown rad, last flight time s
            "group_times": np.full((1, 2, 4), np.nan),
            "turn": np.zeros(1),
        }

    speed_estimate = property(lambda self: self.rows["estimate"][:, 3] if self.robots else
                              float(self.rows["estimate"][0, 3]), doc="the forward speed estimate, m/s")
    pitch_estimate = property(lambda self: self.rows["estimate"][:, 0] if self.robots else
                              float(self.rows["estimate"][0, 0]), doc="the pitch estimate, rad (+ nose down)")

    heading_estimate = property(lambda self: self.rows["estimate"][:, 6] if self.robots else
                                float(self.rows["estimate"][0, 6]), doc="the heading estimate, rad (+ to the left)")

    def stacks_with(self, first: PronkController) -> bool:
        return (type(self) is type(first) and self.period == first.period
                and np.array_equal(self.estimator, first.estimator) and self.back_emf == first.back_emf
                and self.detector_settings == first.detector_settings)

    def set_turn(self, turn: float) -> None:
        raise InputError("the closed-loop pronk steers itself toward its commanded yaw rate")

    def step(self, sensors: Sensors) -> np.ndarray:
        if sensors.gyro is None:
            raise InputError("the closed-loop pronk needs a gyro: run it with gyro=gyro_preset('vg941-3d')")
        one = sensors.leg_angle.ndim == 1
        if one:
            angle, speed, duty = sensors.leg_angle[None], sensors.leg_speed[None], sensors.duty[None]
            bus, gyro = np.array([sensors.bus_voltage]), sensors.gyro[None]
        else:
            angle, speed, duty, bus, gyro = (sensors.leg_angle, sensors.leg_speed, sensors.duty, sensors.bus_voltage,
                                             sensors.gyro)
        out = _closed_period(self.driving, sensors.time, duty, bus, angle, speed, gyro, *self._constants,
                             SIDE_SIGN, SCALE_RANGE[0], SCALE_RANGE[1], YAW_PER_TURN, MAX_TURN, *self._arrays)
        if out >= 0:
            self._no_transition(out)
        return self.rows["duty"][0] if one else self.rows["duty"]


@njit(cache=True, nogil=True)
def _closed_period(robots, time, duty, bus, angle, speed, gyro, estimator, blanking_time, low_current, settle_time,
                   high_current, samples, period, back_emf, next_state, clocks, lifts, group_legs, side_sign,
                   scale_low, scale_high, yaw_per_turn, max_turn, state, t0, gait, gains, start, stop, sweep_scale,
                   target, target_speed, kp, kd, leg_state, detector, timer, count, fired, first, current, out,
                   command, loop_gains, base_speed, bias, rest, estimate, group_times, turn):  # pragma: no cover - compiled
    """One period of every robot's closed-loop pronk: the estimates, touchdown sensing, the flight timeout,
    the machines, the stride's feedback at the front group's liftoff, the servo (into ``out``)."""
    for r in robots:                                         # gyro: bias at rest, then pitch and rates
        if time < start[r]:
            for a in range(3):
                rest[r, a] += gyro[r, a]
            rest[r, 3] += 1.0
        else:
            if rest[r, 3] > 0.0:
                for a in range(3):
                    bias[r, a] = rest[r, a] / rest[r, 3]
                rest[r, 3] = 0.0
            estimate[r, 1] = gyro[r, 1] - bias[r, 1]
            estimate[r, 0] += estimate[r, 1] * period
            estimate[r, 2] = gyro[r, 2] - bias[r, 2]
            estimate[r, 6] += estimate[r, 2] * period
            if abs(estimate[r, 5]) < abs(command[r, 2]):          # the commanded heading turns until the turn angle
                estimate[r, 5] += command[r, 1] * period
    _sense(robots, time, duty, bus, speed, estimator, blanking_time, low_current, settle_time, high_current, samples,
           period, detector, timer, count, fired, first, current)
    n_groups = state.shape[1]
    before = np.empty((robots.size, n_groups), dtype=np.int64)
    for k in range(robots.size):
        r = robots[k]
        for g in range(n_groups):
            before[k, g] = state[r, g]
            if state[r, g] == FLIGHT and time - group_times[r, g, 0] > loop_gains[r, 5]:
                for i in range(group_legs.shape[1]):         # the flight timed out: a touchdown
                    if group_legs[g, i]:
                        fired[r, i] = True
    code = _machines(robots, time, next_state, clocks, lifts, group_legs, state, t0, gait, gains, start, stop,
                     sweep_scale, fired, detector, timer, count, target, target_speed, kp, kd, leg_state)
    for k in range(robots.size):
        r = robots[k]
        for g in range(n_groups):
            legs = group_legs[g]
            mean_angle, n = 0.0, 0
            for i in range(legs.size):
                if legs[i]:
                    mean_angle += angle[r, i]
                    n += 1
            world = mean_angle / n + estimate[r, 0]
            if before[k, g] == FLIGHT and state[r, g] == STANCE_1:          # touchdown
                group_times[r, g, 3] = time - group_times[r, g, 0]
                group_times[r, g, 1] = time
                group_times[r, g, 2] = world
            elif before[k, g] == STANCE_2 and state[r, g] == FLIGHT:        # liftoff
                group_times[r, g, 0] = time
                if g == 0 and not np.isnan(group_times[r, 0, 1]):
                    _stride_feedback(r, time, world, command, loop_gains, base_speed, estimate, group_times, turn,
                                     gait, sweep_scale, side_sign, scale_low, scale_high, yaw_per_turn, max_turn)
    servo_duty(robots, angle, speed, bus, target, target_speed, kp, kd, back_emf, out)
    return code


@njit(cache=True, nogil=True)
def _stride_feedback(r, time, world, command, loop_gains, base_speed, estimate, group_times, turn, gait,
                     sweep_scale, side_sign, scale_low, scale_high, yaw_per_turn, max_turn):  # pragma: no cover
    """At the front group's liftoff: the stance's speed into the estimate, then the speed and yaw-rate laws."""
    kp_v, ki_v, weight, kp_y, length, calibration = (loop_gains[r, 0], loop_gains[r, 1], loop_gains[r, 2],
                                                     loop_gains[r, 3], loop_gains[r, 6], loop_gains[r, 7])
    stance = time - group_times[r, 0, 1]
    if stance > 0.0:
        v = calibration * length * (math.sin(world) - math.sin(group_times[r, 0, 2])) / stance
        estimate[r, 3] = v if np.isnan(estimate[r, 3]) else estimate[r, 3] + weight * (v - estimate[r, 3])
    error = command[r, 0] - estimate[r, 3]
    estimate[r, 4] += ki_v * error
    scale = min(max(1.0 + kp_v * error + estimate[r, 4], scale_low), scale_high)
    estimate[r, 4] = min(max(estimate[r, 4], scale_low - 1.0), scale_high - 1.0)   # no wind-up past the range
    for g in range(gait.shape[1]):
        gait[r, g, 1] = base_speed[r, g] * scale
    turning = abs(estimate[r, 5]) < abs(command[r, 2])
    u = (command[r, 1] / yaw_per_turn if turning else 0.0) + kp_y * (estimate[r, 5] - estimate[r, 6])
    turn[r] = min(max(u, -max_turn), max_turn)
    for i in range(sweep_scale.shape[1]):
        sweep_scale[r, i] = 1.0 + turn[r] * side_sign[i]
