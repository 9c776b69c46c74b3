"""Pitch feedback inside the pronk (§5.5): either §5.3 method driven by the pitch the gyro estimates.

Signs (SI inside). Pitch p about the body's +y (left) axis, positive NOSE DOWN,
the package's sign (the thesis's gamma is nose up: gamma = -p, see
:mod:`rhex.control.pitch_control`); pitch moment N the same way; hip angle from
straight down, positive = toe moving back; plane phi positive = front toes lower.

Estimate (only :class:`Sensors`: never true pitch, contact or current). The
gyro's readings through §3.5's gyro interface (the decoupling matrix, then each
axis's error polynomial), with the rotary-stage calibration (§3.6) of the robot's
own unit (:func:`rhex.estimation.calibration_file.robot_calibration`, or
``gyro_calibration=``), less a bias
averaged over the last ``BIAS_WINDOW`` s of the stand before the pronk starts
(§3.3: "the average output of the gyro for a one second period at the
beginning of the experiment"), are integrated as a
quaternion, one exponential-map step per control period (Eq. 17), from the
level stance at the pronk's start (the robot stands on level ground on equal
straight legs). Pitch is that attitude's z-y'-x'' pitch, pitch rate the
y reading. In the sagittal model the body's x and z rates are zero and those
readings are noise plus a few tenths of a percent of the y rate (the unit's
axis misalignment), so this is the integral of the y reading to second order.

Methods, each acting in a leg group's own phase (Fig. 39):

* ``kinematic``: in each group's stance, N = -(kp p + kd q) (q the pitch rate)
  through Eq. 32's torques (:func:`rhex.control.pitch_control.hip_torques`: front
  legs 1, 4 and rear legs 3, 6; middle none) added to the servo's duty by Eq. 10
  (:class:`rhex.control.pitch_control.MotorDuty`). A nose-down error (p > 0) gives
  N < 0: nose up.
* ``plane``: in each group's flight, the front and rear legs' touchdown angles are
  moved by Eq. 34's change for the plane phi = k p, clamped to the planes every leg
  reaches with the middle legs at Table 7's front theta_td (18 deg), and the stance
  sweep that follows starts from there. A nose-down error gives phi > 0: front toes
  first, the pivot of §5.3's hypothesis, nose up (the drop test's sign,
  :mod:`rhex.experiments.pitch_drop`). In the thesis's pitch this is phi = -k gamma.
  The change is Eq. 34's angles at phi less those at 0, so with no pitch error the
  posture is Table 7's (the rear legs keep 15 deg; Eq. 34 alone would put them at
  the middle legs' 18 deg); the rear legs' change is computed at 18 deg, which
  moves a 15 deg toe 0.84 (sin 15 / sin 18) of the height asked.
* ``none``: the same estimate, no feedback.

Each method is the pronk's ``pitch`` hook (:class:`rhex.control.pronk.PronkHook`):
it estimates first each period, may move a group's targets right after that
group's machine stepped (plane: the phase it acts in is the group's phase for
the coming period, so the period of a touchdown keeps the flight's plane and
that of a liftoff takes a new one), and may add to the duty last (kinematic).

Gains (:meth:`PitchGains.of`), chosen to remove an error within one stance, the
only phase in which either method acts. Kinematic, taking N as the moment
Eq. 33 says it is, on the body's pitch inertia I (Table 9) over Eq. 20's stance
time T: kd = I / T (a rate error q stopped by a moment held one stance), kp =
2 I / T^2 (an angle error p undone from rest in one stance), damping ratio
1/(2 sqrt 2) = 0.35. Plane: §5.3 has no model for it, only a hypothesis tested by
drops, so k = 1 / S, S = 1.55 deg of liftoff pitch per deg of plane, the drop
test's slope (``rhex pitch-drop --method plane``: -1, +1 deg -> +1.5, -1.6 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from rhex.control.interface import Sensors
from rhex.control.legs import FRONT_PAIR, REAR_PAIR
from rhex.control.pitch_control import (MAX_LEG_ANGLE, MotorDuty, StanceGeometry, hip_torques, reachable_planes,
                                        touchdown_plane_angles)
from rhex.control.pronk import TABLE7_BACK, TABLE7_FRONT, GaitParams, PronkController
from rhex.control.schedule import Schedule
from rhex.control.servo import ServoGroup
from rhex.errors import InputError
from rhex.estimation.calibration_file import GyroCalibration, robot_calibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.estimation.quaternions import (IDENTITY_XYZW, euler_rpy_from_quaternion, quaternion_from_rotation_vector,
                                         quaternion_multiply)
from rhex.model.slip import stance_time
from rhex.params import RobotParams

METHODS = ("none", "kinematic", "plane")
BIAS_WINDOW = 1.0                 # s, §3.3's one-second average
DROP_PLANE_SLOPE = 1.55           # deg of liftoff pitch per deg of plane: the drop test (module docstring)


@dataclass(frozen=True)
class PitchGains:
    """Feedback gains: kinematic N*m/rad and N*m*s/rad, plane rad/rad."""

    kp: float
    kd: float
    plane: float

    @classmethod
    def of(cls, params: RobotParams) -> "PitchGains":
        """The module docstring's choice, from Table 9's pitch inertia and Eq. 20's stance time."""
        inertia = params.body.pitch_inertia
        stance = stance_time(params.total_mass, params.total_stiffness)   # Eq. 20
        return cls(kp=2 * inertia / stance ** 2, kd=inertia / stance, plane=1.0 / DROP_PLANE_SLOPE)

    def scaled(self, factor: float) -> "PitchGains":
        if not (math.isfinite(factor) and 0.0 < factor <= 1000.0):
            raise InputError(f"gain scale = {factor} is out of range; allowed: above 0, at most 1000")
        return replace(self, kp=self.kp * factor, kd=self.kd * factor, plane=self.plane * factor)


class GyroPitch:
    """Pitch (rad, nose down) and pitch rate (rad/s) from the gyro's readings: each corrected by ``interface``
    (§3.5), the bias averaged at rest, then one quaternion step per period (module docstring)."""

    def __init__(self, period: float, interface: GyroInterface):
        self.period = period
        self.interface = interface
        self.rest_sum = np.zeros(3)
        self.rest_count = 0
        self.bias = np.zeros(3)
        self.q = np.array(IDENTITY_XYZW)
        self.pitch = 0.0
        self.rate = 0.0
        self.running = False

    def rest(self, gyro: np.ndarray) -> None:
        """A reading taken standing still: it goes into the bias."""
        self.rest_sum += self.interface.correct(gyro[None])[0]
        self.rest_count += 1

    def start(self) -> None:
        """Fix the bias and start integrating from level."""
        if self.rest_count:
            self.bias = self.rest_sum / self.rest_count
        self.q = np.array(IDENTITY_XYZW)
        self.running = True

    def update(self, gyro: np.ndarray) -> None:
        rate = self.interface.correct(gyro[None])[0] - self.bias
        self.q = quaternion_multiply(self.q, quaternion_from_rotation_vector(rate * self.period))
        self.pitch = float(euler_rpy_from_quaternion(self.q)[1])
        self.rate = float(rate[1])


class PitchFeedback:
    """The ``none`` method: the estimate, and no feedback. The pronk's hook (:class:`rhex.control.pronk.PronkHook`);
    per step it keeps the estimate and the command (``history``: time s, pitch rad, command N*m or rad)."""

    def __init__(self, params: RobotParams, gains: PitchGains, calibration: GyroCalibration):
        """``calibration``: the gyro's (§3.5-3.6), whose interface corrects its readings."""
        self.gains = gains
        self.preset = calibration.gyro
        self.gyro = GyroPitch(1.0 / params.sim.control_rate, GyroInterface.from_calibration(calibration))
        self.command = 0.0                 # N*m (kinematic) or rad (plane), the latest
        self.history: list[tuple[float, float, float]] = []
        self.active_steps = 0              # steps the method acted (kinematic: a motor carried torque)
        self.limited_steps = 0             # ... of which saturated (kinematic) or clamped (plane)

    def reads(self) -> dict[str, str]:
        """The gyro its calibration is of."""
        return {"gyro": self.preset}

    def sense(self, sensors: Sensors, schedule: Schedule) -> None:
        """Bias over the last ``BIAS_WINDOW`` s before the start, then integrate from it."""
        if sensors.gyro is None:
            raise InputError("pitch-controlled pronking needs a gyro: fit it with **fitted_sensors(controller)")
        g = self.gyro
        if g.running:
            g.update(sensors.gyro)
        elif schedule.started(sensors.time):
            g.start()
            g.update(sensors.gyro)
        elif sensors.time >= schedule.start_time - BIAS_WINDOW:
            g.rest(sensors.gyro)

    def adjust(self, servo: ServoGroup, phase: str) -> None:
        """No change of the groups' set-points."""

    def duty(self, duty: np.ndarray, sensors: Sensors, stance: np.ndarray) -> np.ndarray:
        self.history.append((sensors.time, self.gyro.pitch, self.command))
        return duty


class KinematicFeedback(PitchFeedback):
    """``kinematic``: in stance, Eq. 32's torques of N = -(kp p + kd q) added to the servo's duty (Eq. 10)."""

    def __init__(self, params: RobotParams, gains: PitchGains, calibration: GyroCalibration):
        super().__init__(params, gains, calibration)
        self.geometry = StanceGeometry.of(params)
        self.motor_duty = MotorDuty(params)

    def moment(self) -> float:
        """Kinematic command N (N*m, + nose down) from the estimate."""
        return -(self.gains.kp * self.gyro.pitch + self.gains.kd * self.gyro.rate)

    def duty(self, duty: np.ndarray, sensors: Sensors, stance: np.ndarray) -> np.ndarray:
        if self.gyro.running:
            self.command = self.moment()
            loaded = stance & (np.abs(sensors.leg_angle) <= MAX_LEG_ANGLE)
            torque = np.where(loaded, hip_torques(self.command, sensors.leg_angle, self.geometry), 0.0)
            if (torque != 0.0).any():
                duty, saturated = self.motor_duty.add_torque(duty, torque, sensors)
                self.active_steps += 1
                self.limited_steps += bool(saturated.any())
        return super().duty(duty, sensors, stance)


class PlaneFeedback(PitchFeedback):
    """``plane``: in flight, the front and rear legs' touchdown angles moved by Eq. 34's change for phi = k p;
    the change stays through the stance that follows (module docstring)."""

    ROWS = ((FRONT_PAIR, 0), (REAR_PAIR, 2))         # the pairs' rows of Eq. 34's (front, middle, rear) posture

    def __init__(self, params: RobotParams, gains: PitchGains, calibration: GyroCalibration, middle_angle: float):
        """``middle_angle``: the middle legs' touchdown angle (rad, toes ahead), Eq. 34's chosen leg."""
        super().__init__(params, gains, calibration)
        self.params = params
        self.middle_angle = middle_angle
        self.plane_range = reachable_planes(middle_angle, params)
        self.level_posture = touchdown_plane_angles(middle_angle, 0.0, params)
        self.offset = np.zeros(6)          # rad, the plane's change of each leg's stance/flight targets
        self._posture: tuple[np.ndarray, bool] | None = None    # this period's Eq. 34 angles, and clamped

    def plane(self) -> tuple[float, bool]:
        """Plane command phi (rad, + front toes lower) from the estimate, and whether it was clamped."""
        wanted = self.gains.plane * self.gyro.pitch
        low, high = self.plane_range
        phi = min(max(wanted, low), high)
        return phi, phi != wanted

    def sense(self, sensors: Sensors, schedule: Schedule) -> None:
        super().sense(sensors, schedule)
        self._posture = None

    def adjust(self, servo: ServoGroup, phase: str) -> None:
        """Flight: the offset from this period's plane; stance: the last flight's; otherwise none."""
        if phase == "flight" and self.gyro.running:
            if self._posture is None:      # Eq. 34's posture for this period's plane, once
                phi, clamped = self.plane()
                self.command = phi
                self._posture = touchdown_plane_angles(self.middle_angle, phi, self.params), clamped
            angles, clamped = self._posture
            for pair, k in self.ROWS:
                self.offset[servo.legs & pair] = angles[k] - self.level_posture[k]
            self.active_steps += 1
            self.limited_steps += clamped
        elif phase != "stance":
            for pair, _ in self.ROWS:
                self.offset[servo.legs & pair] = 0.0
        for pair, _ in self.ROWS:
            legs = servo.legs & pair
            servo.target[legs] += self.offset[legs]


class PitchControlledPronk(PronkController):
    """The Table 7 pronk with pitch feedback on the gyro's estimate (module docstring) as its ``pitch`` hook;
    needs ``Sensors.gyro``, which it corrects with ``gyro_calibration`` (None: the robot's own unit's). The hook's
    estimate, command and ``history`` are read through this controller."""

    name = "pitch-pronk"

    def __init__(self, params: RobotParams, method: str, gains: PitchGains | None = None,
                 front: GaitParams = TABLE7_FRONT, back: GaitParams = TABLE7_BACK, *,
                 gyro_calibration: GyroCalibration | None = None, **kwargs):
        if method not in METHODS:
            raise InputError(f"pitch method {method!r} is unknown; allowed: {', '.join(METHODS)}")
        super().__init__(params, front, back, **kwargs)
        if self.start_time < BIAS_WINDOW:
            raise InputError(f"the pronk must start at least {BIAS_WINDOW:g} s after the run (the gyro bias is "
                             f"averaged over that long standing, §3.3); got start_time = {self.start_time:g} s")
        self.method = method
        gains = PitchGains.of(params) if gains is None else gains
        calibration = robot_calibration() if gyro_calibration is None else gyro_calibration
        self.pitch = (PlaneFeedback(params, gains, calibration, front.touchdown_angle) if method == "plane" else
                      KinematicFeedback(params, gains, calibration) if method == "kinematic" else
                      PitchFeedback(params, gains, calibration))

    feedback = property(lambda self: self.pitch.gains)
    gyro = property(lambda self: self.pitch.gyro)
    command = property(lambda self: self.pitch.command)
    history = property(lambda self: self.pitch.history)
    active_steps = property(lambda self: self.pitch.active_steps)
    limited_steps = property(lambda self: self.pitch.limited_steps)
