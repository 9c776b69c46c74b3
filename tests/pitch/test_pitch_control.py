"""Kinematic pitch control (Eq. 24-33) and touchdown planes (Eq. 34) against exact kinematics and the MuJoCo model."""

import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from rhex.control.interface import Sensors
from rhex.control.legs import FRONT_PAIR, REAR_PAIR
from rhex.control.pitch_control import (SINGULAR_ANGLE, MotorDuty, StanceGeometry, check_moment,
                                        hip_torques, pitch_jacobian, pitch_torques, reachable_planes,
                                        reaction_factor, touchdown_plane_angles)
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.model import build_model
from rhex.params import RobotParams

P = RobotParams()
G = StanceGeometry.of(P)
D, L = G.half_length, G.leg_length
DEG = math.radians(1.0)


def pitch_of_world_angles(t1, t3):
    """Eq. 27 exactly: rigid legs, toes on the floor, leg angles to the vertical (this package's signs)."""
    return math.asin(L * (math.cos(t3) - math.cos(t1)) / (2 * D))


def pitch_of_hip_angles(t1, t3):
    """The same stance with the encoders' hip angles (relative to the body): 2d sin p = l cos(t3+p) - l cos(t1+p)."""
    return brentq(lambda p: 2 * D * math.sin(p) - L * math.cos(t3 + p) + L * math.cos(t1 + p), -0.5, 0.5)


def gradient(f, t1, t3, h=1e-6):
    return ((f(t1 + h, t3) - f(t1 - h, t3)) / (2 * h), (f(t1, t3 + h) - f(t1, t3 - h)) / (2 * h))


POSTURES = [(1, 1), (1, -1), (-1, -0.5), (0.3, 1), (-1, -1), (1, 0.5)]   # (front, rear) in units of the scale


@pytest.mark.parametrize("scale", [1.0, 10.0])
def test_jacobian_is_eq27_differentiated_to_second_order(scale):
    """In the thesis's variables (legs' angles to the vertical) the small-angle row is good to 0.6 % at 10 deg."""
    for a, b in POSTURES:
        t1, t3 = a * scale * DEG, b * scale * DEG
        np.testing.assert_allclose(pitch_jacobian(t1, t3, G), gradient(pitch_of_world_angles, t1, t3),
                                   rtol=6e-3 * (scale / 10) ** 2 + 1e-6)


def test_jacobian_at_encoder_angles_converges_at_first_order():
    """With hip angles relative to the body the error is about 0.8 |theta| (rad) and vanishes with the angles."""
    for scale in (0.5, 2.0, 10.0):
        for a, b in POSTURES:
            t1, t3 = a * scale * DEG, b * scale * DEG
            np.testing.assert_allclose(pitch_jacobian(t1, t3, G), gradient(pitch_of_hip_angles, t1, t3),
                                       rtol=0.9 * scale * DEG)


def test_eq32_reaction_factor_from_the_parameters():
    assert reaction_factor(0.1, 7.6, 0.2) == pytest.approx(0.247, abs=1e-3)       # the thesis's I0 = 0.1 kg*m^2
    assert G.reaction == pytest.approx(0.171 / (0.171 + 7.6 * 0.2 ** 2))          # Table 9
    assert G.reaction == pytest.approx(0.360, abs=5e-4)


def test_eq32_torques_give_the_commanded_moment_through_eq33():
    """Per leg N = (1/J - c) tau (Eq. 33); the thesis's 100 N*m at 10 deg is 6.0 and 6.2 N*m, opposite ways."""
    t = -10 * DEG                                   # toes 10 deg ahead (§5.4)
    front, rear = pitch_torques(100.0, t, t, G)
    j1, j3 = pitch_jacobian(t, t, G)
    assert (1 / j1 - G.reaction) * front == pytest.approx(100.0)
    assert (1 / j3 - G.reaction) * rear == pytest.approx(100.0)
    assert front == pytest.approx(-5.98, abs=0.01) and rear == pytest.approx(6.25, abs=0.01)
    # Eq. 31 (no reaction correction) is within 2 % of Eq. 32 at this posture
    assert front == pytest.approx(j1 * 100.0, rel=0.03) and rear == pytest.approx(j3 * 100.0, rel=0.03)


def test_singular_posture():
    """Torques fall with theta towards zero leg angle (§5.2) and are zero inside the singular band; middle zero."""
    angles = np.array([4.0, 3.5, 3.1]) * DEG
    front, _ = pitch_torques(50.0, -angles, -angles, G)
    np.testing.assert_allclose(front / angles, front[0] / angles[0], rtol=5e-3)     # ~linear in theta
    inside = pitch_torques(50.0, -0.9 * SINGULAR_ANGLE, 0.5 * SINGULAR_ANGLE, G)
    assert inside == (0.0, 0.0)
    tau = hip_torques(50.0, np.full(6, -10 * DEG), G)
    assert np.all(tau[~(FRONT_PAIR | REAR_PAIR)] == 0.0) and np.all(tau[FRONT_PAIR] < 0) and np.all(tau[REAR_PAIR] > 0)


def test_a_moment_that_saturates_every_motor_is_refused():
    for n in (-100.0, 0.0, 100.0):                  # the thesis's commands pass
        check_moment(n, 10 * DEG, P)
    with pytest.raises(InputError, match=r"saturates every motor.*6\.3 N\*m.*\|N\| <= 105\.4 N\*m"):
        check_moment(106.0, 10 * DEG, P)
    with pytest.raises(InputError, match="singular posture"):
        check_moment(10.0, 2 * DEG, P)


def test_motor_duty_inverts_eq10_and_saturates():
    est, md = MotorCurrentEstimator(P), MotorDuty(P)
    rng = np.random.default_rng(1)
    duty = rng.uniform(-0.6, 0.6, 6)       # within the drive's 15 A peak at these speeds
    speed = rng.uniform(-10, 10, 6)
    current = est(duty, 24.5, speed)
    back, saturated = md(current, 24.5, speed)
    np.testing.assert_allclose(back, duty, atol=1e-12)
    assert not saturated.any()
    big, saturated = md(np.full(6, 40.0), 24.5, np.zeros(6))
    assert saturated.all() and np.all(est(big, 24.5, np.zeros(6)) <= P.drive.peak_current + 1e-9)
    sensors = Sensors(bus_voltage=24.5, leg_speed=speed)
    added, _ = md.add_torque(duty, np.full(6, 0.5), sensors)
    np.testing.assert_allclose(est(added, 24.5, speed) - current, 0.5 * P.motor.speed_constant / P.motor.gear_ratio)


@pytest.mark.parametrize("middle, planes", [(15, (-1.0, -0.5, 0.0, 0.5, 1.0, 1.5)), (21, (-2.0, 2.0)), (5, (0.1,))])
def test_touchdown_plane_puts_every_toe_on_the_plane_in_the_mujoco_model(middle, planes):
    rob = build_model(P, "sagittal")
    data = mujoco.MjData(rob.model)
    for plane in planes:
        phi = plane * DEG
        angles = touchdown_plane_angles(middle * DEG, phi, P)
        assert angles[1] == pytest.approx(-middle * DEG)
        rob.set_standing(data, hip_angles=angles, height=0.5)
        data.qpos[rob.spring_qpos] = 0.0              # legs at their full length, which the geometry takes
        mujoco.mj_kinematics(rob.model, data)
        toes = data.geom_xpos[rob.toe_geoms]
        # distance of each toe sphere's centre above the plane, whose normal is (sin phi, 0, cos phi)
        above = toes[:, 0] * math.sin(phi) + toes[:, 2] * math.cos(phi)
        np.testing.assert_allclose(above - above[1], 0.0, atol=1e-9)
        if plane > 0:                                            # front toes lowest: they touch first
            assert toes[0, 2] < toes[1, 2] < toes[2, 2]


def test_unreachable_planes_are_refused_naming_the_reach():
    low, high = reachable_planes(15 * DEG, P)
    assert (math.degrees(low), math.degrees(high)) == pytest.approx((-1.09, 1.54), abs=0.01)
    with pytest.raises(InputError, match=r"\+2 deg is unreachable.*front toe.*reachable at this middle angle: "
                                         r"-1\.09 to \+1\.54 deg"):
        touchdown_plane_angles(15 * DEG, 2 * DEG, P)
    with pytest.raises(InputError, match="rear toe"):
        touchdown_plane_angles(15 * DEG, -2 * DEG, P)
    with pytest.raises(InputError, match="beyond 30 deg"):
        touchdown_plane_angles(28 * DEG, -2 * DEG, P)
    with pytest.raises(InputError, match="middle leg angle"):
        touchdown_plane_angles(40 * DEG, 0.0, P)


def test_pitch_control_does_not_import_mujoco():
    code = "import sys, rhex.control.pitch_control; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_drop_controllers_time_touchdowns_with_the_shared_sensing():
    """Both drop rigs' controllers detect touchdown with rhex.control.touchdown.TouchdownSensing (Eq. 10's
    estimate and the detectors): a current step on legs 1 and 4 is timed once, after two samples."""
    from rhex.control.pitch_control import KinematicPitchDrop, TouchdownPlaneDrop
    p = RobotParams()
    for ctl in (KinematicPitchDrop(p, 0.0, np.full(6, -0.2)), TouchdownPlaneDrop(p, np.full(6, -0.2))):
        sensors = Sensors(bus_voltage=24.0, leg_angle=np.full(6, -0.2))
        for k in range(5):
            sensors.time = k * 1e-3
            sensors.duty = np.where(FRONT_PAIR, 0.5, 0.0)
            ctl.step(sensors)
        assert ctl.touchdown_time is ctl.touchdown.first
        np.testing.assert_array_equal(ctl.touchdown_time[FRONT_PAIR], 1e-3)
        assert np.isnan(ctl.touchdown_time[~FRONT_PAIR]).all()
