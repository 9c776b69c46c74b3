"""The gyro-accelerometer Kalman filter and the rest bias estimate, against closed forms.

Motions are body rates in closed form on a robot turning in place (no
translation), so the specific force is exactly gravity seen in body axes,
R(q)ᵀ g e_z; the true attitude is the exact integral of the held rates.
"""

import dataclasses
import math

import numpy as np
import pytest

from rhex.estimation.bias import RestSettings, rest_bias
from rhex.estimation.fusion import FusionSettings, fuse
from rhex.estimation.integrators import integrate_quaternion
from rhex.estimation.quaternions import (
    dcm_from_quaternion,
    euler_rpy_from_quaternion,
    quaternion_from_rotation_vector,
    quaternion_multiply,
)
from rhex.sensing.gyro import DEG, GyroUnit, gyro_preset

DT = 1e-3
G = 9.8062
N = 1e-4        # gyro white-noise density, rad/s/√Hz
D = 0.05        # accelerometer noise density, m/s²/√Hz (large, so that measurement noise rules the tilt error)
WALK = 1e-5     # the filter's bias random walk, rad/s²/√Hz


def turning_in_place(duration_s, *, yaw_rate=0.3, amplitude=20 * DEG, level=False):
    """Body rates (N, 3), true attitudes (N + 1, 4) [x, y, z, w] and specific force (N, 3) at each sample's midpoint."""
    t = (np.arange(round(duration_s / DT)) + 0.5) * DT
    rates = np.zeros((t.size, 3))
    if not level:
        rates[:, 0] = amplitude * 2 * math.pi * 0.2 * np.cos(2 * math.pi * 0.2 * t)
        rates[:, 1] = amplitude * 2 * math.pi * 0.13 * np.sin(2 * math.pi * 0.13 * t)
    rates[:, 2] = yaw_rate
    truth = integrate_quaternion(rates, sample_period_s=DT)
    midpoint = quaternion_multiply(truth[:-1], quaternion_from_rotation_vector(rates * DT / 2))
    return rates, truth, dcm_from_quaternion(midpoint)[:, 2, :] * G


def sensed(rates, force, bias, seed):
    rng = np.random.default_rng(seed)
    gyro = rates + bias + rng.standard_normal(rates.shape) * N / math.sqrt(DT)
    accel = force + rng.standard_normal(force.shape) * D * math.sqrt(0.5 / DT)
    return gyro, accel


def settings(**changes):
    """The filter matched to the test's sensors: no rate-proportional error, no dynamics or turn terms."""
    base = FusionSettings(gyro_noise_density_rad_s_per_sqrt_hz=N, gyro_bias_walk_rad_s2_per_sqrt_hz=WALK,
                          accelerometer_noise_density_m_s2_per_sqrt_hz=D, gravity_m_s2=G, rate_error_fraction=0.0,
                          dynamic_tilt_rad_per_g=0.0, turn_speed_m_s=0.0, initial_bias_std_rad_s=1.0 * DEG)
    return dataclasses.replace(base, **changes)


def euler_errors(estimate, truth):
    e = euler_rpy_from_quaternion(estimate) - euler_rpy_from_quaternion(truth)
    return (e + math.pi) % (2 * math.pi) - math.pi


def steady_state():
    """Tilt and bias standard deviations of the angle + bias filter from the continuous Riccati equation.

    Per tilt axis x = [θ, b], θ̇ = -b + w (density N²), ḃ = w_b (density q_b), one
    measurement of θ per window T with variance r, i.e. density R = r T:
    P_θb = √(q_b R), P_θθ = √(R (N² + 2 √(q_b R))), P_bb = P_θθ P_θb / R.
    r is the window-averaged accelerometer noise in rad plus the gyro's walk within the window, N² T / 3.
    """
    window = 1.0
    r = D**2 / (2 * DT * round(window / DT)) / G**2 + N**2 * window / 3
    density = r * window
    p_tb = math.sqrt(WALK**2 * density)
    p_tt = math.sqrt(density * (N**2 + 2 * p_tb))
    return math.sqrt(p_tt), math.sqrt(p_tt * p_tb / density)


def test_filter_recovers_a_constant_bias_and_bounds_the_tilt_error():
    rates, truth, force = turning_in_place(300.0)
    bias = np.array([0.5, -0.4, 0.3]) * DEG
    gyro, accel = sensed(rates, force, bias, seed=0)
    result = fuse(gyro, accel, sample_period_s=DT, settings=settings(), initial_quaternion_xyzw=truth[0])
    sigma_tilt, sigma_bias = steady_state()          # 0.058° and 0.0031 °/s
    settled = slice(150_000, None)                   # after ten time constants of the bias loop ((q_b/R)^(-1/4) = 19 s)
    errors = euler_errors(result.attitude_xyzw, truth)
    assert np.sqrt(np.mean(errors[settled, :2] ** 2, axis=0)) == pytest.approx([sigma_tilt] * 2, rel=0.6)
    assert np.all(np.sqrt(np.mean(errors[settled, :2] ** 2, axis=0)) < 1.5 * sigma_tilt)
    # The filter's own tilt variance agrees with the closed form; its heading variance only grows.
    filter_tilt = np.sqrt(result.attitude_variance_nav_rad2[settled, :2].mean(axis=0))
    assert np.all((filter_tilt > 0.5 * sigma_tilt) & (filter_tilt < 1.2 * sigma_tilt))
    assert math.sqrt(result.attitude_variance_nav_rad2[-1, 2]) > 30 * sigma_tilt   # the heading is not observed
    assert np.all(np.abs(result.gyro_bias_rad_s[-1, :2] - bias[:2]) < 3 * sigma_bias)
    assert result.acceptance == 1.0
    # Integrating the same gyro tilts by degrees (the turning keeps the x/y bias's drift on a circle).
    integrated = integrate_quaternion(gyro, sample_period_s=DT, initial_quaternion_xyzw=truth[0])
    assert np.max(np.abs(euler_errors(integrated, truth)[:, :2])) > 5 * DEG
    assert np.max(np.abs(errors[settled, :2])) < 0.3 * DEG


def test_yaw_is_not_corrected_and_drifts_as_the_integration_does():
    rates, truth, force = turning_in_place(60.0, level=True)
    bias = np.array([0.0, 0.0, 0.2]) * DEG
    gyro, accel = sensed(rates, force, bias, seed=1)
    result = fuse(gyro, accel, sample_period_s=DT, settings=settings(), initial_quaternion_xyzw=truth[0])
    integrated = integrate_quaternion(gyro, sample_period_s=DT, initial_quaternion_xyzw=truth[0])
    fused_yaw = euler_errors(result.attitude_xyzw, truth)[:, 2]
    integrated_yaw = euler_errors(integrated, truth)[:, 2]
    t = np.arange(truth.shape[0]) * DT
    # Both drift by b_z t = 12° to within 2.5 %; the filter's vertical bias stays within 0.005 °/s of its start.
    assert fused_yaw[-1] == pytest.approx(0.2 * DEG * 60.0, rel=0.025)
    assert np.max(np.abs(fused_yaw - integrated_yaw)) < 0.025 * 12.0 * DEG
    assert np.max(np.abs(fused_yaw - bias[2] * t)) < 0.025 * 12.0 * DEG
    assert abs(result.gyro_bias_rad_s[-1, 2]) < 0.005 * DEG
    assert np.max(np.abs(euler_errors(result.attitude_xyzw, truth)[10_000:, :2])) < 0.3 * DEG   # after the first windows


def at_rest(duration_s, seed):
    count = round(duration_s / DT)
    rng = np.random.default_rng(seed)
    force = np.tile([0.0, 0.0, G], (count, 1)) + rng.standard_normal((count, 3)) * 2e-3 * math.sqrt(0.5 / DT)
    gyro = np.zeros((count, 3)) + rng.standard_normal((count, 3)) * N / math.sqrt(DT)
    return gyro, force


@pytest.mark.parametrize("window_s", [1.0, DT])
def test_an_impact_spike_is_rejected_and_does_not_tilt_the_estimate(window_s):
    gyro, force = at_rest(30.0, seed=2)
    spiked = force.copy()
    spiked[20_000:20_030] = [2.0 * G, 0.0, 3.0 * G]   # 30 ms: 2 g forward, 3 g up, as a hard stance impact
    chosen = settings(accelerometer_noise_density_m_s2_per_sqrt_hz=2e-3, window_s=window_s)
    clean = fuse(gyro, force, sample_period_s=DT, settings=chosen)
    hit = fuse(gyro, spiked, sample_period_s=DT, settings=chosen)
    spike_windows = (hit.window_end > 20_000) & (hit.window_end - round(window_s / DT) < 20_030)
    assert not np.any(hit.accepted[spike_windows])
    # Rejected, the spike only costs the clean run's update(s) of those windows: the tilts then differ by less
    # than one window's measurement noise, √(D²/(2 Δt n) / g² + N² T / 3) = 0.009° for the 1 s window.
    bound = 0.01 * DEG
    assert np.max(np.abs(euler_errors(hit.attitude_xyzw, clean.attitude_xyzw)[:, :2])) < bound
    # With both gates open the same spike tilts it by far more.
    open_gates = dataclasses.replace(chosen, magnitude_gate=math.inf, innovation_gate=math.inf)
    tilted = fuse(gyro, spiked, sample_period_s=DT, settings=open_gates)
    assert np.max(np.abs(euler_errors(tilted.attitude_xyzw, clean.attitude_xyzw)[:, :2])) > 10 * bound


def test_hops_are_averaged_out_while_the_per_sample_filter_rejects_them():
    """Flight at 0 g and stance at 2.6 g with a ±0.5 g fore-aft push, 5.3 hops a second, mean exactly g."""
    count = 120_000
    t = np.arange(count) * DT
    period, stance = 0.19, 0.09
    phase = np.mod(t, period)
    in_stance = phase < stance
    lift = math.pi / 2 * period / stance   # a half sine over the stance whose hop mean is 1: peak π/2 · period/stance
    force = np.zeros((count, 3))
    force[in_stance, 2] = G * lift * np.sin(math.pi * phase[in_stance] / stance)
    force[in_stance, 0] = 0.5 * G * np.sin(2 * math.pi * phase[in_stance] / stance)
    assert force[:, 2].reshape(-1, 1000).mean() == pytest.approx(G, rel=0.01)
    rng = np.random.default_rng(4)
    gyro = rng.standard_normal((count, 3)) * N / math.sqrt(DT) + np.array([0.05, -0.05, 0.0]) * DEG
    windowed = fuse(gyro, force, sample_period_s=DT, settings=settings(dynamic_tilt_rad_per_g=0.023))
    tilt = euler_errors(windowed.attitude_xyzw, np.tile([0.0, 0.0, 0.0, 1.0], (count + 1, 1)))[:, :2]
    # A window holds 5.26 hops; the part hop leaves at most ±0.5 g·(stance/π)/1 s = 0.014 g (0.8°) in one window,
    # of alternating sign, and the filter averages many windows: the tilt stays well inside 0.5°.
    assert np.max(np.abs(tilt[20_000:])) < 0.5 * DEG
    # The gyro alone would have drifted 0.05 °/s x 120 s = 6°.
    per_sample = fuse(gyro, force, sample_period_s=DT, settings=settings(window_s=DT))
    assert per_sample.acceptance < 0.1


def test_rest_bias_converges_to_the_true_bias_within_its_standard_error():
    sigma = N / math.sqrt(DT)                       # per-sample noise, rad/s
    true_error = sigma / math.sqrt(1000)            # §3.3's one second at 1 kHz
    normalised, reported = [], []
    for seed in range(300):
        gyro, force = at_rest(2.0, seed)
        force[:300, 2] += 0.5 * np.sin(np.arange(300) * 0.2)   # settling on the springs: not still
        bias = np.array([0.3, -0.2, 0.1]) * DEG
        estimate = rest_bias(gyro + bias, force, sample_rate_hz=1 / DT, gravity_m_s2=G)
        assert (estimate.start, estimate.stop) == (1000, 2000)
        normalised.append((estimate.bias_rad_s - bias) / true_error)
        reported.append(estimate.standard_error_rad_s / true_error)
    assert np.std(normalised) == pytest.approx(1.0, abs=0.1)
    assert np.mean(normalised) == pytest.approx(0.0, abs=0.1)
    assert np.mean(reported) == pytest.approx(1.0, abs=0.1)


def test_rest_bias_of_the_gyro_model_matches_its_true_bias():
    spec = gyro_preset("vg941-3d")
    unit = GyroUnit.draw(spec, unit_seed=0)
    _, force = at_rest(2.0, seed=9)
    rng_state = np.random.default_rng(5).bit_generator.state
    rng = np.random.default_rng(5)
    reported = unit.measure(np.zeros((2000, 3)), sample_rate_hz=1 / DT, rng=rng)
    # The same draws without noise or quantisation give the bias alone.
    quiet = dataclasses.replace(spec, angle_random_walk_rad_s_per_sqrt_hz=0.0, quantisation_step_rad_s=1e-15)
    replay = np.random.default_rng()
    replay.bit_generator.state = rng_state
    noiseless = GyroUnit(spec=quiet, unit_seed=0, misalignment_matrix=unit.misalignment_matrix,
                         scale_factor_errors=unit.scale_factor_errors)
    true_bias = noiseless.measure(np.zeros((2000, 3)), sample_rate_hz=1 / DT, rng=replay)
    estimate = rest_bias(reported, force, sample_rate_hz=1 / DT, gravity_m_s2=G)
    window = slice(estimate.start, estimate.stop)
    assert np.all(np.abs(estimate.bias_rad_s - true_bias[window].mean(axis=0)) < 4 * estimate.standard_error_rad_s)
    assert np.all(estimate.standard_error_rad_s < 0.01 * DEG)


def test_rest_bias_refuses_a_robot_that_never_stands_still():
    gyro, force = at_rest(2.0, seed=0)
    force[:, 0] += 3.0 * np.sin(np.arange(force.shape[0]) * 0.05)
    with pytest.raises(ValueError, match="not still"):
        rest_bias(gyro, force, sample_rate_hz=1 / DT, gravity_m_s2=G, settings=RestSettings())


def test_ten_minutes_at_1_khz_keep_unit_quaternions():
    """600 000 steps do not let the attitude drift off the unit sphere (its speed: benchmarks/bench_attitude.py)."""
    count = 600_000
    gyro, force = at_rest(count * DT, seed=3)
    result = fuse(gyro, force, sample_period_s=DT, settings=settings())
    assert result.attitude_xyzw.shape == (count + 1, 4)
    assert np.allclose(np.linalg.norm(result.attitude_xyzw, axis=1), 1.0, atol=1e-12)
