"""The §2.3 validation: Eq. 10 is the plant exactly without its omissions, the estimate is aligned with the period
it estimates, the regression recovers a known coefficient, and the experiment is deterministic given its seed."""

import numpy as np
import pytest

from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.experiments.current_validation import (
    CurrentSettings,
    current_fit,
    current_validation,
    plant_input_estimate,
    robot_estimate,
)
from rhex.params import LEG_SETS, RobotParams, load_params, on_leg_set
from rhex.simulation import Simulation


@pytest.fixture
def random_run(random_duty):
    """A run of seeded duties in [-0.4, 0.4], new every period: the sharpest current steps there are."""

    def simulate(params, duration=0.5):
        return Simulation(params, "3d", seed=1).run(random_duty(0.4), duration)

    return simulate


def test_eq10_is_the_plant_current_exactly_without_inductance_and_below_the_limits(random_run):
    params = load_params(sets=["motor.inductance=0"])
    log = random_run(params)
    current = log.motor[: log.n, 1, :]
    # the drive's limits never act: every current stays below the continuous limit, so the I^2t one cannot trip
    assert 3.0 < np.abs(current).max() < params.drive.continuous_current
    # the battery's resistance is in the bus voltage Eq. 10 takes as measured; the speed is the angle turned per period
    assert np.abs(plant_input_estimate(log, params) - current[:-1]).max() < 1e-9
    # the same comparison with the winding inductance (120 uH) fails: the mean current lags each duty step
    default = random_run(RobotParams())
    assert np.abs(plant_input_estimate(default, RobotParams()) - default.motor[: default.n - 1, 1, :]).max() > 0.1


def test_robot_estimate_is_eq10_of_the_period_just_ended_from_its_readings(random_run):
    fine = load_params(sets=["sensors.encoder_counts=1099511627776", "sensors.voltage_noise=0",
                             "sensors.voltage_resolution=1e-9"])
    log = random_run(fine, duration=0.3)
    n, rob = log.n, log.robot
    hip_angle = log.qpos[:n][:, rob.hip_qpos[rob.motor_to_joint]]
    period_speed = np.diff(hip_angle, axis=0) / log.period            # mean hip speed over each period
    eq10 = MotorCurrentEstimator(fine)
    # the bus voltage read at the period's end: its last physics substep's, which the log's period mean is not
    expected = eq10(log.motor[: n - 1, 0, :], log.scalars[1:n, 4][:, None], period_speed)
    estimate = robot_estimate(log, fine)
    assert estimate.shape == (n - 1, 6)
    assert np.abs(estimate - expected).max() < 1e-6
    # a period out of step (readings from the start of the period, not its end) is far off
    assert np.abs(estimate[1:] - expected[:-1]).max() > 0.1


@pytest.mark.parametrize("coefficient, intercept", [(0.81, 0.0), (1.25, 0.3)])
def test_regression_recovers_a_known_coefficient(coefficient, intercept):
    rng = np.random.default_rng(5)
    estimate = rng.uniform(-10.0, 10.0, (4000, 6))
    noise = rng.normal(0.0, 0.2, estimate.shape)
    measured = coefficient * estimate + intercept + noise
    fit = current_fit(estimate, measured, full_scale=10.0)
    assert fit["regression_slope"] == pytest.approx(coefficient, abs=0.002)
    assert fit["regression_intercept_a"] == pytest.approx(intercept, abs=0.01)
    if intercept == 0.0:
        assert fit["regression_coefficient"] == pytest.approx(coefficient, abs=0.002)
        assert fit["rms_error_corrected_a"] == pytest.approx(0.2, abs=0.005)     # only the noise is left
        error = estimate - measured
        assert fit["rms_error_a"] == pytest.approx(np.sqrt(np.mean(error ** 2)))
        assert fit["rms_error_pct_fs"] == pytest.approx(10.0 * fit["rms_error_a"])
        # a model that overestimates by 1/a: the error grows with current, (1/a - 1) A per measured A
        assert fit["error_current_correlation"] > 0.9
        assert fit["error_current_slope"] == pytest.approx(1 / coefficient - 1, abs=0.005)


def test_validation_runs_are_deterministic_given_the_seed():
    params = RobotParams()
    settings = CurrentSettings(duration=1.5)
    first = current_validation(params, settings, seed=2)
    again = current_validation(params, settings, seed=2)
    other = current_validation(params, settings, seed=3)
    assert first.failures == [] and first.status() == (0, None)
    for name in ("walking", "pronking"):
        s = first.runs[name].summary
        assert s == again.runs[name].summary
        assert s["rms_error_a"] != other.runs[name].summary["rms_error_a"]
        assert s["complete"] and s["samples"] == 6 * 499
        budget = s["error_budget_a"]
        assert budget["total"] == s["rms_error_a"]
        assert 0.28 < budget["hall_sensor_alone"] < 0.34
        # Eq. 10's own omission (the winding's lag) and the readings' errors are each far below the Hall
        # sensor's; they are not additive (the lag and the end-of-period readings partly cancel: pronking
        # measured 0.043 A on the plant's inputs, 0.041 A from the robot's readings)
        assert max(budget["eq10_on_plant_inputs"], budget["with_measured_bus_voltage"]) < budget["hall_sensor_alone"] / 2
        assert budget["with_measured_bus_voltage"] < budget["total"]


@pytest.mark.parametrize("sets", [[], ["leg.damping=5"], ["leg.compliance_angle=0.3", "leg.stiffness=2000"]])
def test_the_runs_leg_sets_keep_the_users_values(sets):
    """The walk runs on the radial legs and the pronk on --legs, each with --set on top, whichever leg set the
    parameters came on (as ``load_params`` builds them)."""
    for given in LEG_SETS:
        for legs in LEG_SETS:
            assert on_leg_set(load_params(None, sets, given), legs) == load_params(None, sets, legs)
