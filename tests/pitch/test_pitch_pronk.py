"""Pitch feedback in the pronk: the gyro's pitch estimate tracks the truth within a derived bound, and a
nose-down error commands nose-up torques (kinematic) and a front-toes-first plane (plane)."""

import math

import numpy as np
import pytest

from rhex.control.interface import Sensors
from rhex.control.pitch_pronk import BIAS_WINDOW, GyroPitch, PitchControlledPronk
from rhex.control.pronk import TABLE7_BACK, TABLE7_FRONT
from rhex.errors import InputError
from rhex.experiments.pitch_pronking import factory, timed_trial, trial_settings
from rhex.params import LEG_SETS, RobotParams
from rhex.sensing.gyro import gyro_preset

PARAMS = RobotParams().with_overrides(LEG_SETS["four-bar"])    # pitch-pronk's default legs
SPEC = gyro_preset("vg941-3d")


def test_quaternion_estimate_integrates_a_pitch_rate_about_body_y():
    g = GyroPitch(1e-3)
    for _ in range(100):
        g.rest(np.array([0.01, -0.02, 0.03]))
    g.start()
    for _ in range(500):
        g.update(np.array([0.01, -0.02 + 0.4, 0.03]))     # 0.4 rad/s nose down for 0.5 s, bias removed
    assert g.pitch == pytest.approx(0.2, abs=1e-9) and g.rate == pytest.approx(0.4)


def test_estimate_tracks_true_pitch_over_a_5_s_pronk():
    """Bound on e = estimate(t) - pitch(t - L), L the preset's latency in control periods, over T = 5 s:
    bias left after averaging T_w = 1 s at rest, 3 N T / sqrt(T_w), plus the robot's own mean rate in that
    window times T; angle random walk 3 N sqrt(T); quantisation step / 2 per sample; the rectangle rule and
    the sensor data's sampling instant, each at most one period of the largest rate, plus the rectangle
    rule's Euler-Maclaurin remainder, dt^2 / 12 times the total variation of the pitch acceleration (from the
    log). Then the undelayed error adds the largest pitch change over L."""
    settings = trial_settings(1, timeout=1.4 + 0.05 + 5.0)
    _, log, ctl = timed_trial(PARAMS, 0, settings, factory("none"))
    assert log.complete and log.n == round(settings.timeout / log.period)
    dt, n = log.period, log.n
    k0 = int(math.ceil(ctl.start_time / dt))
    pitch, rate = log.body_pose()["pitch_rad"], log.body_pose()["pitch_rate_radps"]
    estimate = np.array([h[1] for h in ctl.history])
    lag = round(SPEC.latency_s / dt)
    duration = (n - k0) * dt
    assert duration >= 4.95
    noise = SPEC.angle_random_walk_rad_s_per_sqrt_hz
    window = slice(k0 - round(BIAS_WINDOW / dt), k0)
    moved = abs(pitch[window.stop] - pitch[window.start]) / BIAS_WINDOW
    fast = np.abs(rate[k0 - lag:]).max()
    jerk = np.abs(np.diff(np.diff(rate[k0 - lag:]))).sum() / dt      # total variation of the acceleration
    bound = (3 * noise * duration / math.sqrt(BIAS_WINDOW) + moved * duration + 3 * noise * math.sqrt(duration)
             + SPEC.quantisation_step_rad_s / 2 * duration + 2 * dt * fast + dt ** 2 / 12 * jerk)
    delayed_error = np.abs(estimate[k0 + lag:] - pitch[k0:n - lag]).max()
    assert delayed_error < bound
    span = pitch[k0:].max() - pitch[k0:].min()
    assert bound < 0.1 * span                 # meaningful against the pronk's pitch range (measured 1.06 of 19.8 deg)
    swing = np.abs(pitch[k0:] - pitch[k0 - lag:n - lag]).max()      # the largest pitch change over L
    assert np.abs(estimate[k0:] - pitch[k0:]).max() < bound + swing


def _stream(method: str, rate_after_start: float, until: float):
    """Feed a controller an ideal stream: encoders on target, 24 V, a constant gyro bias, zero rate while
    standing and ``rate_after_start`` (rad/s, body y) from the start. Returns the controller and last duty."""
    ctl = PitchControlledPronk(PARAMS, method, start_time=1.2)
    bias = np.array([1e-3, -2e-3, 5e-4])
    duty = np.zeros(6)
    for k in range(int(round(until / ctl.period))):
        t = k * ctl.period
        rate = np.array([0.0, rate_after_start if t >= ctl.start_time else 0.0, 0.0])
        sensors = Sensors(time=t, leg_angle=ctl.target.copy(), leg_speed=np.zeros(6), bus_voltage=24.0,
                          duty=duty, gyro=rate + bias)
        duty = ctl.step(sensors)
    return ctl, duty, sensors


def test_nose_down_error_commands_nose_up_hip_torques():
    # crouch 0.4 s, then stance_1 (no touchdown needed for the first stance); 5 ms into it
    until = 1.2 + 0.4 + 0.006
    kin, duty_k, sensors = _stream("kinematic", 0.1, until)
    _, duty_n, _ = _stream("none", 0.1, until)
    assert kin.leg_state.tolist() == [2] * 6 and kin.gyro.pitch > 0.03     # stance_1, nose down ~2.3 deg
    assert kin.command < 0                                                  # N < 0: nose up
    assert kin.command == pytest.approx(-(kin.feedback.kp * kin.gyro.pitch + kin.feedback.kd * 0.1))
    assert sensors.leg_angle[0] < 0 and sensors.leg_angle[2] < 0          # toes ahead: off the singular posture
    # front hips (legs 1, 4) pushed towards +theta (toe back: ground lifts the front), rear (3, 6) towards
    # -theta (ground pushes the rear down): both nose up (rhex.control.pitch_control); middle untouched
    assert np.all(duty_k[[0, 3]] > duty_n[[0, 3]]) and np.all(duty_k[[2, 5]] < duty_n[[2, 5]])
    assert duty_k[[1, 4]] == pytest.approx(duty_n[[1, 4]])


def test_nose_down_error_puts_the_front_toes_first():
    # crouch 0.4 s, sweep 0.13 s, then flight; 20 ms in (the touchdown detector is still blanked)
    ctl, _, _ = _stream("plane", 0.02, 1.2 + 0.4 + 0.13 + 0.02)
    assert ctl.leg_state.tolist() == [4] * 6 and ctl.gyro.pitch > 0
    assert ctl.command == pytest.approx(ctl.feedback.plane * ctl.gyro.pitch) and ctl.command > 0
    front, rear = ctl.target[[0, 3]], ctl.target[[2, 5]]
    # front toes lower: the front legs nearer straight down than Table 7's -18 deg; rear ones farther from it
    assert np.all(front > -TABLE7_FRONT.touchdown_angle) and np.all(rear < -TABLE7_BACK.touchdown_angle)
    assert ctl.target[[1, 4]] == pytest.approx(-TABLE7_FRONT.touchdown_angle)


def test_bad_controller_inputs():
    with pytest.raises(InputError, match="unknown"):
        PitchControlledPronk(PARAMS, "pid", start_time=1.2)
    with pytest.raises(InputError, match="at least 1 s"):
        PitchControlledPronk(PARAMS, "none", start_time=0.2)
    ctl = PitchControlledPronk(PARAMS, "none", start_time=1.2)
    with pytest.raises(InputError, match="needs a gyro"):
        ctl.step(Sensors(bus_voltage=24.0))
