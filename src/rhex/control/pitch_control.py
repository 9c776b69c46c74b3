"""Pitch control in stance (§5.3): kinematic pitch control (Eq. 24-33) and touchdown-plane control (Eq. 34).

Conventions (SI inside). Hip angle theta from straight down, positive = toe
moving backwards under the hip; pitch p and pitch moment N about the body's +y
(left) axis, positive nose DOWN; hip torque positive towards positive theta.
Hips at x = +d (front), 0 (middle), -d (rear), d = body.length / 2 (0.2 m),
leg length l (0.14 m, Table 9).

Sign mapping. The thesis's leg angles are toe-AHEAD positive (its "+10 deg
touchdown angle" puts the toes ahead of the hips, as in pronking) and its pitch
gamma is nose-UP positive (Eq. 27, sin gamma = l (cos th1 - cos th3) / 2d:
front hip higher); both turn about -y, so its theta, gamma, tau and N are each
minus ours. Eq. 31 multiplies an angle by a moment, so in this package's signs
it reads

    tau_1 = +l theta_1 N / (2d),   tau_2 = 0,   tau_3 = -l theta_3 N / (2d),

from Eq. 28's small-angle pitch row dp/dtheta_1 = l theta_1 / 2d,
dp/dtheta_3 = -l theta_3 / 2d (:func:`pitch_jacobian`). A command's sign flips
too: the thesis's "+100 N*m" (front hips pushed up, rear down) is N = -100 N*m here.

Eq. 32-33. Each hip torque also acts back on the body (Newton III); the thesis
scales that reaction by c = I0 / (I0 + m d^2) (the parallel-axis argument of
Fig. 50), so per leg N = (1/J_i - c) tau_i, and Eq. 32 ("proportional to") gives
each of the front and rear legs the full N:

    tau_i = N / (1/J_i - c) = N J_i / (1 - c J_i).

The thesis's hard-coded 0.247 is 0.1 / (0.1 + 7.6 * 0.2^2) = 0.2475, i.e. I0 = 0.1 kg*m^2
with m = 7.6 kg, d = 0.2 m; Table 9's 0.171 kg*m^2 gives c = 0.360, used here (:func:`reaction_factor` of the model's
parameters). Each motor of the front pair (legs 1, 4) and of the rear pair (3,
6) gets its leg's tau_i (reading: the thesis's tau is a motor's torque). So read,
the thesis's 100 N*m at its 10 deg touchdown angle asks 6.0 and 6.2 N*m, in
opposite directions front and rear, just inside Table 9's 6.3 N*m hip torque:
N is a command scale that saturates the front and rear motors against each
other, not a physical moment. Eq. 33 credits each leg with a kinematic leverage
2d / (l theta) = 16 at 10 deg; statically (massless legs, no slip) the torques of
N = 100 N*m turn the robot with sum(-tau_i (1 - x_i sin theta_i / l)) = 5.5 N*m
over the four motors (reaction plus the tangential toe forces). A command beyond the torque limit at every motor that carries it (front
and rear; the middle motors carry none) is refused (:func:`check_moment`).

The singular posture (§5.2). At zero leg angle the Jacobian's pitch row
vanishes: hip torques do not move pitch. Eq. 32's torques then go to zero with
theta and change sign with it; they do not blow up. What blows up is Eq. 33's
pitch moment per unit torque, 2d / (l theta): the model claims unbounded
leverage where it has none. J is evaluated at the encoder angle (relative to the
body), but the exact stance kinematics depend on theta + p (relative to the
vertical). This controller does not know p (the attitude estimator is not wired
to it), so J's sign can be trusted only for |theta| well above |p|. Within
``SINGULAR_ANGLE`` (3 deg, chosen: above the 2.3 deg of pitch the zero-command
drop reaches in its stance, and well below the thesis's 10 deg touchdown angle)
a leg's pitch torque is set to zero.

Touchdown plane (Eq. 34). The toes go on a plane turned by phi about +y
(positive = front toes lower: they touch first), with the middle leg at its
chosen angle. With the body level, a hip at x_i is x_i sin phi + const above the
plane and its toe centre is (l - r) cos(theta_i - phi) below the hip (r the toe
sphere's radius), so every toe sphere touches the plane at once when

    cos(theta_i - phi) = cos(theta_2 - phi) + x_i sin phi / (l - r).

The thesis's cos theta_2 = cos theta_1 - d sin phi / l (leg 1 front, 2 middle)
is this to first order in phi, for point toes, and its sign of phi is ours.
Reading: Eq. 34 says "choose theta_1", but the text says the middle leg is
chosen, so the middle leg is the one chosen here. A toe cannot sit lower than
its leg reaches: with the middle leg at the thesis's 15 deg, only -1.09 to
+1.54 deg can be reached (Eq. 34's own approximation allows +-1.37 deg), so the
thesis's +-2 deg planes are refused. They need the middle leg at 21 deg or more.

Controllers here see only :class:`rhex.control.interface.Sensors`; nothing here imports MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rhex.control.interface import N_LEGS, Controller, Sensors
from rhex.control.legs import FRONT_PAIR, REAR_PAIR
from rhex.control.pd import PDServo
from rhex.control.stand import HOLD_KD, HOLD_KP
from rhex.control.state_machine import State, StateMachine
from rhex.control.touchdown import TouchdownSensing, TouchdownSettings
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.model.slip import stance_time
from rhex.params import RobotParams

THESIS_REACTION_FACTOR = 0.247   # Eq. 32
THESIS_EQ32_INERTIA = 0.1        # kg*m^2, Eq. 32's I0 (Table 9 has 0.171)
THESIS_EQ32_MASS = 7.6            # kg, Eq. 32's m
THESIS_EQ32_HALF_LENGTH = 0.2     # m, Eq. 32's d
SINGULAR_ANGLE = math.radians(3.0)   # chosen: see the module docstring
MAX_LEG_ANGLE = math.radians(30.0)   # chosen: the range of `rhex drop-test --leg-angle`; §5.3 expects < 20 deg in stance


def reaction_factor(pitch_inertia: float, mass: float, half_length: float) -> float:
    """Eq. 32: the share of a hip's reaction torque that turns the body about its centre, I0 / (I0 + m d^2)."""
    return pitch_inertia / (pitch_inertia + mass * half_length ** 2)


@dataclass(frozen=True)
class StanceGeometry:
    """The planar stance model of Fig. 49: hips at +-d, legs of length l, Eq. 32's reaction factor c."""

    half_length: float   # d, m
    leg_length: float    # l, m
    reaction: float      # c, 1

    @classmethod
    def of(cls, params: RobotParams) -> "StanceGeometry":
        d = params.body.length / 2
        return cls(d, params.leg.length, reaction_factor(params.body.pitch_inertia, params.body.mass, d))


def pitch_jacobian(theta_front: np.ndarray | float, theta_rear: np.ndarray | float,
                   geometry: StanceGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 28's pitch row, dp/dtheta_front and dp/dtheta_rear (rad/rad), in this package's signs.

    Small-angle, as Eq. 28: sin theta ~ theta and cos p ~ 1, which in the thesis's variables (legs' angles
    to the vertical, Eq. 27) is good to second order, 0.5 % at 10 deg. Here theta is the encoder angle,
    relative to the body, taken for the angle to the vertical, theta + p: as the body pitches it turns the
    legs with it, which makes the error first order, about 0.8 |theta| (rad): 1.4 % at 1 deg, 14 % at 10 deg."""
    k = geometry.leg_length / (2 * geometry.half_length)
    return k * np.asarray(theta_front, dtype=float), -k * np.asarray(theta_rear, dtype=float)


def pitch_torques(moment: float, theta_front: np.ndarray | float, theta_rear: np.ndarray | float,
                  geometry: StanceGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 32: front and rear hip torques (N*m, per motor) for a commanded pitch moment N (N*m, nose down),
    zero for a leg within ``SINGULAR_ANGLE`` of straight down (§5.2)."""
    out = []
    for theta, jac in zip((theta_front, theta_rear), pitch_jacobian(theta_front, theta_rear, geometry)):
        tau = moment * jac / (1.0 - geometry.reaction * jac)
        out.append(np.where(np.abs(np.asarray(theta, dtype=float)) < SINGULAR_ANGLE, 0.0, tau))
    return out[0], out[1]


def hip_torques(moment: float, leg_angle: np.ndarray, geometry: StanceGeometry) -> np.ndarray:
    """The six motors' pitch torques (N*m) from their encoder angles (rad): Eq. 32 front and rear, middle zero."""
    tau = np.zeros(N_LEGS)
    tau[FRONT_PAIR], tau[REAR_PAIR] = pitch_torques(moment, leg_angle[FRONT_PAIR], leg_angle[REAR_PAIR], geometry)
    return tau


def check_moment(moment: float, touchdown_angle: float, params: RobotParams) -> tuple[float, float]:
    """Front and rear torques (N*m per motor) of ``moment`` at the drop rig's posture, every leg at
    ``touchdown_angle`` (rad, toes ahead); InputError if they exceed the hip's maximum torque at every motor
    that carries them (front and rear: the middle motors carry none) or if the posture is singular."""
    if not (math.isfinite(moment)):
        raise InputError(f"pitch moment {moment} N*m is not a finite number")
    if not SINGULAR_ANGLE <= touchdown_angle <= MAX_LEG_ANGLE:
        raise InputError(f"touchdown angle {math.degrees(touchdown_angle):g} deg is out of range; allowed: "
                         f"{math.degrees(SINGULAR_ANGLE):g} to {math.degrees(MAX_LEG_ANGLE):g} deg (below "
                         f"{math.degrees(SINGULAR_ANGLE):g} deg the legs are in the singular posture of §5.2, where "
                         "the kinematic method is disabled)")
    geometry = StanceGeometry.of(params)
    front, rear = (float(t) for t in pitch_torques(moment, -touchdown_angle, -touchdown_angle, geometry))
    limit = params.motor.stall_torque_nominal
    if abs(front) > limit and abs(rear) > limit:
        jac = abs(pitch_jacobian(-touchdown_angle, -touchdown_angle, geometry)[0])
        allowed = limit * (1.0 / jac + geometry.reaction)
        raise InputError(
            f"pitch moment {moment:g} N*m saturates every motor that carries it: at a "
            f"{math.degrees(touchdown_angle):g} deg touchdown angle Eq. 32 asks {front:+.2f} N*m of each front hip "
            f"and {rear:+.2f} N*m of each rear hip, beyond the {limit:g} N*m maximum hip torque (Table 9, "
            f"motor.stall_torque_nominal); allowed at this angle: |N| <= {allowed:.4g} N*m")
    return front, rear


class MotorDuty:
    """Hip torque -> motor current (I = tau K_s / N) -> duty, inverting Eq. 10 with the measured bus voltage
    and the encoder speed; saturated at duty +-1 and at the drive's peak current (§2.4)."""

    def __init__(self, params: RobotParams):
        self.estimator = MotorCurrentEstimator(params)
        self.amps_per_nm = params.motor.speed_constant / params.motor.gear_ratio
        self.peak = params.drive.peak_current

    def __call__(self, current: np.ndarray, bus_voltage: float, hip_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Duty (6,) giving ``current`` (A) by Eq. 10, and the mask of motors that cannot reach it."""
        e = self.estimator
        v = max(bus_voltage, 1.0)
        xi = hip_speed * (e.gear_ratio / e.speed_constant)
        reach_high = np.minimum(e(np.ones_like(xi), v, hip_speed), self.peak)
        reach_low = np.maximum(e(-np.ones_like(xi), v, hip_speed), -self.peak)
        target = np.minimum(np.maximum(current, reach_low), reach_high)
        # Eq. 10 solved for d: R_amp I d^2 - V d + (xi + R_a I) = 0, the root continuous with d = (xi + R_a I) / V.
        c = xi + e.r_a * target
        duty = 2.0 * c / (v + np.sqrt(np.maximum(v * v - 4.0 * e.r_amp * target * c, 0.0)))
        return np.minimum(np.maximum(duty, -1.0), 1.0), target != current

    def add_torque(self, duty: np.ndarray, torque: np.ndarray, sensors: Sensors) -> tuple[np.ndarray, np.ndarray]:
        """The duty that adds ``torque`` (N*m per motor) to what ``duty`` draws by Eq. 10, and the mask of motors
        that cannot reach it; a motor given no torque keeps its duty."""
        acting = torque != 0.0
        base = self.estimator(duty, sensors.bus_voltage, sensors.leg_speed)
        added, saturated = self(base + torque * self.amps_per_nm, sensors.bus_voltage, sensors.leg_speed)
        return np.where(acting, added, duty), saturated & acting


class KinematicPitchDrop(Controller):
    """The §5.4 drop rig's kinematic pitch control: every leg servoed to the touchdown posture; from the
    first detected touchdown (estimated current, :mod:`rhex.control.touchdown`), for one stance time (Eq. 20,
    pi sqrt(m / k), the time the legs are loaded), the Eq. 32 torque of ``moment`` is added to each front and
    rear motor's servo current. A leg that turns beyond ``MAX_LEG_ANGLE`` has skidded or left the floor,
    outside the small-angle stance model: it drops out of the method for the rest of the stance (so that the
    method and the servo do not fight at the boundary), and the servo alone brings it back."""

    name = "kinematic_pitch"
    state_names = ("flight", "stance", "rebound")

    def __init__(self, params: RobotParams, moment: float, hold_angles: np.ndarray):
        super().__init__()
        self.moment = moment
        self.target = np.broadcast_to(np.asarray(hold_angles, dtype=float), (N_LEGS,)).copy()
        self.servo = PDServo(HOLD_KP, HOLD_KD)                                  # the stand controller's gains
        self.window = stance_time(params.total_mass, params.total_stiffness)   # Eq. 20
        self.geometry = StanceGeometry.of(params)
        self.motor_duty = MotorDuty(params)
        self.touchdown = TouchdownSensing(params, TouchdownSettings())
        self.touchdown_time = self.touchdown.first      # s, each leg's first detected touchdown
        self.stance_start: float | None = None
        self.stance_steps = 0
        self.saturated_steps = np.zeros(N_LEGS, dtype=np.int64)
        self.dropped = np.zeros(N_LEGS, dtype=bool)     # legs that left the stance model this stance
        self.time = 0.0
        self.fired = np.zeros(N_LEGS, dtype=bool)
        self.machine = StateMachine(
            [State("flight", self.flying), State("stance", self.standing, entry=self.start_stance),
             State("rebound", lambda: None)],
            [("flight", "touchdown", "stance"), ("stance", "elapsed", "rebound")], "flight")

    def start_stance(self) -> None:
        self.stance_start = self.time
        self.dropped[:] = False

    def flying(self) -> str | None:
        return "touchdown" if self.fired.any() else None

    def standing(self) -> str | None:
        return "elapsed" if self.time - self.stance_start >= self.window else None

    def step(self, sensors: Sensors) -> np.ndarray:
        self.time = sensors.time
        self.fired = self.touchdown.update(sensors)
        self.machine.step()
        self.leg_state[:] = self.machine.index
        duty = self.servo(sensors.leg_angle, sensors.leg_speed, self.target)
        if self.machine.state.name != "stance":
            return duty
        self.dropped |= np.abs(sensors.leg_angle) > MAX_LEG_ANGLE
        torque = np.where(self.dropped, 0.0, hip_torques(self.moment, sensors.leg_angle, self.geometry))
        duty, saturated = self.motor_duty.add_torque(duty, torque, sensors)
        self.stance_steps += 1
        self.saturated_steps += saturated
        return duty


class TouchdownPlaneDrop(Controller):
    """The §5.4 drop rig's touchdown-plane control: every hip servoed to its plane angle (Eq. 34) through flight
    and stance; each leg's touchdown is detected from the estimated current (:mod:`rhex.control.touchdown`) to
    record the touchdown order the method sets."""

    name = "touchdown_plane"
    state_names = ("flight", "stance")

    def __init__(self, params: RobotParams, hold_angles: np.ndarray):
        super().__init__()
        self.target = np.broadcast_to(np.asarray(hold_angles, dtype=float), (N_LEGS,)).copy()
        self.servo = PDServo(HOLD_KP, HOLD_KD)                                  # the stand controller's gains
        self.touchdown = TouchdownSensing(params, TouchdownSettings())
        self.touchdown_time = self.touchdown.first      # s, each leg's first detected touchdown

    def step(self, sensors: Sensors) -> np.ndarray:
        self.touchdown.update(sensors)
        self.leg_state[:] = ~np.isnan(self.touchdown_time)
        return self.servo(sensors.leg_angle, sensors.leg_speed, self.target)


def _plane_posture(middle_angle: float, plane: float, params: RobotParams) -> tuple[np.ndarray, str | None]:
    """Hip angles (front, middle, rear) on the plane and, if a leg cannot reach it, why."""
    reach = params.leg.length - params.leg.toe_radius   # hip axis to toe-sphere centre
    theta_mid = -middle_angle
    side = 1.0 if theta_mid - plane > 0.0 else -1.0      # front and rear toes on the middle toe's side of the normal
    angles = np.array([0.0, theta_mid, 0.0])
    for k, name, x in ((0, "front", params.body.length / 2), (2, "rear", -params.body.length / 2)):
        c = math.cos(theta_mid - plane) + x * math.sin(plane) / reach
        if c > 1.0:
            return angles, (f"the {name} toe would have to be {(c - 1.0) * reach * 1e3:.2f} mm farther from its hip "
                            "than the leg reaches")
        angles[k] = plane + side * math.acos(max(c, -1.0))
        if abs(angles[k]) > MAX_LEG_ANGLE:
            return angles, (f"the {name} hip would have to turn to {math.degrees(angles[k]):.1f} deg, beyond "
                            f"{math.degrees(MAX_LEG_ANGLE):g} deg")
    return angles, None


def reachable_planes(middle_angle: float, params: RobotParams) -> tuple[float, float]:
    """The interval of touchdown planes (rad) every leg reaches with the middle leg at ``middle_angle`` (rad)."""
    bounds = []
    for sign in (-1.0, 1.0):
        good, bad = 0.0, math.pi / 4
        for _ in range(60):          # bisection to ~1e-18 rad
            mid = (good + bad) / 2
            if _plane_posture(middle_angle, sign * mid, params)[1] is None:
                good = mid
            else:
                bad = mid
        bounds.append(sign * good)
    return bounds[0], bounds[1]


def touchdown_plane_angles(middle_angle: float, plane: float, params: RobotParams) -> np.ndarray:
    """Eq. 34, exact for the model's toe spheres: hip angles (rad; front, middle, rear) that put every toe on
    the plane ``plane`` (rad about +y, positive = front toes lower) with the middle leg at ``middle_angle``
    (rad, toes ahead of the hips, the thesis's sign). InputError if a leg cannot reach the plane."""
    if not (math.isfinite(middle_angle) and 0.0 <= middle_angle <= MAX_LEG_ANGLE):
        raise InputError(f"middle leg angle {math.degrees(middle_angle):g} deg is out of range; allowed: 0 to "
                         f"{math.degrees(MAX_LEG_ANGLE):g} deg (toes ahead of the hips)")
    if not (math.isfinite(plane) and abs(plane) < math.pi / 4):
        raise InputError(f"touchdown plane {math.degrees(plane):g} deg is out of range; allowed: below 45 deg")
    angles, why = _plane_posture(middle_angle, plane, params)
    if why is not None:
        low, high = reachable_planes(middle_angle, params)
        raise InputError(f"touchdown plane {math.degrees(plane):+g} deg is unreachable with the middle leg at "
                         f"{math.degrees(middle_angle):g} deg: {why}; reachable at this middle angle: "
                         f"{math.degrees(low):+.2f} to {math.degrees(high):+.2f} deg (toe centres "
                         f"{params.leg.length - params.leg.toe_radius:g} m below the hips at +-"
                         f"{params.body.length / 2:g} m, legs within {math.degrees(MAX_LEG_ANGLE):g} deg)")
    return angles
