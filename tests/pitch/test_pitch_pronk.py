"""Pitch feedback in the pronk: the gyro's pitch estimate tracks the truth within a derived bound, and a
nose-down error commands nose-up torques (kinematic) and a front-toes-first plane (plane)."""

import math

import numpy as np
import pytest
from numpy.polynomial.polynomial import polyval

from rhex.control.interface import Sensors
from rhex.control.pitch_pronk import BIAS_WINDOW, GyroPitch, PitchControlledPronk
from rhex.control.pronk import TABLE7_BACK, TABLE7_FRONT
from rhex.errors import InputError
from rhex.estimation.calibration_file import robot_calibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.experiments.pitch_pronking import PitchPronkSettings, factory, timed_trials
from rhex.params import LEG_SETS, RobotParams
from rhex.sensing.gyro import GyroUnit, band_limit, gyro_preset
from rhex.sensing.gyro_stream import ROBOT_UNIT_SEED

PARAMS = RobotParams().with_overrides(LEG_SETS["four-bar"])    # pitch-pronk's default legs
SPEC = gyro_preset("vg941-3d")


def test_quaternion_estimate_integrates_a_pitch_rate_about_body_y():
    g = GyroPitch(1e-3, GyroInterface())                  # no correction
    for _ in range(100):
        g.rest(np.array([0.01, -0.02, 0.03]))
    g.start()
    for _ in range(500):
        g.update(np.array([0.01, -0.02 + 0.4, 0.03]))     # 0.4 rad/s nose down for 0.5 s, bias removed
    assert g.pitch == pytest.approx(0.2, abs=1e-9) and g.rate == pytest.approx(0.4)


def _held_sum_error(angle, rate, dt, k0, lag, phases=36):
    """The error the VG941-3D's timing alone leaves in a summed rate (an input linear between the log's
    samples): band-limited (Table 4's 1 kHz Butterworth), sampled at its 279 Hz update rate, read after its
    latency and held to the host's 1 kHz instants (the gyro model's step 3), summed from row k0 times dt;
    the largest |sum - angle lag rows earlier| over the run, worst over the gyro's clock phase."""
    n = len(rate)
    t = np.arange(n) * dt
    filtered = band_limit(np.repeat(rate[:, None], 3, axis=1), SPEC.bandwidth_hz, 1 / dt)[:, 0]
    worst = 0.0
    for phase in np.arange(phases) / (phases * SPEC.update_rate_hz):
        newest = np.floor((t[k0:] - SPEC.latency_s - phase) * SPEC.update_rate_hz)
        summed = np.cumsum(np.interp(phase + newest / SPEC.update_rate_hz, t, filtered)) * dt
        worst = max(worst, np.abs(summed[lag:] - angle[k0:n - lag]).max())
    return worst


def test_estimate_tracks_true_pitch_over_a_5_s_pronk():
    """The estimate is the pitch L periods earlier plus the drift the gyro's rate errors predict, within a
    derived bound, over T = 5 s. L: §3.6's 11 ms apparent delay (latency, mean update hold, filter delay).
    Drift: the fitted unit's reading has a scale-factor error and the Table 4 nonlinearity, and the §3.5
    interface with the robot's calibration takes most of them out; the rate error it leaves on the logged true
    pitch rate (noise-free readings of the three axes, corrected), less its mean over the bias window, summed.
    Bound: bias left after averaging T_w = 1 s at rest, 3 N T / sqrt(T_w), plus the robot's own mean rate in
    that window times T, plus the bias wander's 3-sigma change over T_w + T times T; angle random walk 3 N sqrt(T); quantisation step / 2 per sample; and the timing error of the
    update hold, the filter and the 1 kHz rectangle rule, computed from the log for the worst clock phase
    (_held_sum_error; the gyro reads the true rate at the control instant, as the log records it). The
    axis tilt's effect on pitch is second order (about 1e-6 rad here) and left out. Then the undelayed
    error adds the largest pitch change over L."""
    settings = PitchPronkSettings(runs=1, timeout=1.4 + 0.05 + 5.0)
    run, = timed_trials(PARAMS, [0], settings, factory(settings, "none"))
    log, ctl = run.log, run.controller
    assert log.complete and log.n == round(settings.timeout / log.period)
    dt, n = log.period, log.n
    k0 = int(math.ceil(ctl.start_time / dt))
    pitch, rate = log.body_pose()["pitch_rad"][:n], log.body_pose()["pitch_rate_radps"][:n]
    estimate = np.array([h[1] for h in ctl.history])
    apparent = (SPEC.latency_s + 0.5 / SPEC.update_rate_hz
                + math.sqrt(2.0) / (2.0 * math.pi * SPEC.bandwidth_hz))   # the gyro model's own figures
    assert apparent == pytest.approx(0.011)                                  # §3.6
    lag = round(apparent / dt)
    duration = (n - k0) * dt
    assert duration >= 4.95
    unit = GyroUnit.draw(SPEC, unit_seed=ROBOT_UNIT_SEED)                 # the unit the simulation fits
    sensed = unit.sense(np.column_stack([np.zeros(n), rate, np.zeros(n)]))  # the body y rate on the sensing axes
    reported = sensed * (1.0 + unit.scale_factor_errors) + polyval(sensed, SPEC.nonlinearity_coefficients)
    window = slice(k0 - round(BIAS_WINDOW / dt), k0)

    def drift_of(rate_error):
        rate_error = rate_error - rate_error[window].mean()                 # what the bias average takes out
        return rate_error, np.cumsum(rate_error[k0:]) * dt
    rate_error, drift = drift_of(GyroInterface.from_calibration(robot_calibration()).correct(reported)[:, 1] - rate)
    _, raw_drift = drift_of(reported[:, 1] - rate)                          # had the readings not been corrected
    noise = SPEC.angle_random_walk_rad_s_per_sqrt_hz
    moved = abs(pitch[window.stop] - pitch[window.start]) / BIAS_WINDOW
    wander = 3 * SPEC.bias_instability_rad_s * math.sqrt(2 * (BIAS_WINDOW + duration) / SPEC.bias_correlation_time_s)
    predicted = pitch.copy()
    predicted[k0:] += drift                                                 # the angle the noise-free reading sums to
    timing = _held_sum_error(predicted, rate + rate_error, dt, k0, lag)
    bound = (3 * noise * duration / math.sqrt(BIAS_WINDOW) + moved * duration + wander * duration
             + 3 * noise * math.sqrt(duration) + SPEC.quantisation_step_rad_s / 2 * duration + timing)
    delayed_error = np.abs(estimate[k0 + lag:] - predicted[k0:n - lag]).max()
    assert delayed_error < bound
    span = pitch[k0:].max() - pitch[k0:].min()
    assert bound < 0.1 * span                 # meaningful against the pronk's pitch range
    # uncorrected, the nonlinearity's even part would be the estimate's largest error (a drift of some 2 deg in
    # 5 s); the calibration takes out more than nine tenths of it
    assert np.abs(raw_drift).max() > bound and np.abs(drift).max() < 0.1 * np.abs(raw_drift).max()
    swing = np.abs(pitch[k0:] - pitch[k0 - lag:n - lag]).max()      # the largest pitch change over L
    assert np.abs(estimate[k0:] - pitch[k0:]).max() < bound + np.abs(drift).max() + swing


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
    assert kin.gyro.rate == pytest.approx(0.1, rel=0.02)                   # the reading, corrected (§3.5)
    assert kin.command == pytest.approx(-(kin.feedback.kp * kin.gyro.pitch + kin.feedback.kd * kin.gyro.rate))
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
    assert ctl.reads() == {"gyro": "vg941-3d"}                          # its hook's: the robot's own unit's
    with pytest.raises(InputError, match="needs a gyro"):
        ctl.step(Sensors(bus_voltage=24.0))
