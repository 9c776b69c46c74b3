"""Attitude integrators (§3.4) against closed forms, SciPy's Rotation and the kinematics of Fig. 31."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rhex.estimation.integrators import integrate_direction_cosine, integrate_exponential_reference, integrate_quaternion
from rhex.estimation.quaternions import (
    cumulative_quaternion_product,
    dcm_from_quaternion,
    left_product_matrices,
    euler_rpy_from_dcm,
    euler_rpy_from_quaternion,
    quaternion_from_euler_rpy,
    quaternion_from_rotation_vector,
    quaternion_multiply,
    rotation_angle_between,
)

DEG = math.pi / 180.0


def random_unit_quaternion(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def coning_attitude(t, half_cone_rad, cone_rate_rad_s):
    """q(t) = [sin(a/2) u(t), cos(a/2)], u = (cos Ωt, sin Ωt, 0): a fixed tilt about an axis turning in the x-y plane."""
    s, c = math.sin(half_cone_rad / 2), math.cos(half_cone_rad / 2)
    phase = cone_rate_rad_s * np.asarray(t)
    return np.stack([s * np.cos(phase), s * np.sin(phase), np.zeros_like(phase), np.full_like(phase, c)], axis=-1)


def coning_body_rate(t, half_cone_rad, cone_rate_rad_s):
    """ω_body = 2 vec(q* ⊗ q̇) = Ω (-sin a sin Ωt, sin a cos Ωt, -(1 - cos a)) for coning_attitude."""
    phase = cone_rate_rad_s * np.asarray(t)
    a = half_cone_rad
    return cone_rate_rad_s * np.stack(
        [-math.sin(a) * np.sin(phase), math.sin(a) * np.cos(phase), np.full_like(phase, -(1 - math.cos(a)))], axis=-1
    )


def test_constant_rate_matches_closed_form_from_any_initial_attitude():
    rng = np.random.default_rng(1)
    q0 = random_unit_quaternion(rng)
    omega = np.array([0.7, -1.9, 2.4])  # rad/s
    n, dt = 5000, 1e-3
    estimate = integrate_quaternion(np.tile(omega, (n, 1)), sample_period_s=dt, initial_quaternion_xyzw=q0)
    t = np.arange(n + 1) * dt
    exact = quaternion_multiply(q0, quaternion_from_rotation_vector(t[:, None] * omega))
    assert rotation_angle_between(estimate, exact).max() < 1e-12
    scipy_final = Rotation.from_quat(q0) * Rotation.from_rotvec(omega * n * dt)
    assert rotation_angle_between(estimate[-1], scipy_final.as_quat()) < 1e-12


def test_per_sample_periods_are_honoured():
    rng = np.random.default_rng(2)
    rates = rng.normal(0.0, 2.0, (3000, 3))
    periods = rng.uniform(0.5e-3, 1.5e-3, 3000)
    fast = integrate_quaternion(rates, sample_period_s=periods)
    reference = integrate_exponential_reference(rates, sample_period_s=periods)
    assert rotation_angle_between(fast, reference).max() < 1e-12
    assert rotation_angle_between(fast[-1], integrate_quaternion(rates, sample_period_s=1e-3)[-1]) > 1e-3


@pytest.mark.parametrize("count", [0, 1, 15, 16, 17, 255, 70_001])
def test_blocked_product_equals_the_sequential_one_at_every_length(count):
    rng = np.random.default_rng(count)
    rates = rng.normal(0.0, 3.0, (count, 3))
    q0 = random_unit_quaternion(rng)
    fast = integrate_quaternion(rates, sample_period_s=1e-3, initial_quaternion_xyzw=q0)
    reference = integrate_exponential_reference(rates, sample_period_s=1e-3, initial_quaternion_xyzw=q0)
    assert fast.shape == (count + 1, 4)
    assert rotation_angle_between(fast, reference).max() < 1e-12


def test_large_steps_use_the_exact_sine_and_cosine():
    rng = np.random.default_rng(3)
    rates = rng.normal(0.0, 20.0, (500, 3))  # up to about 1.5 rad per 50 ms step
    fast = integrate_quaternion(rates, sample_period_s=0.05)
    assert rotation_angle_between(fast, integrate_exponential_reference(rates, sample_period_s=0.05)).max() < 1e-12


def test_every_step_agrees_with_scipy_rotation_composition():
    rng = np.random.default_rng(4)
    rates = rng.normal(0.0, 3.0, (2000, 3))
    dt = 2e-3
    q = integrate_quaternion(rates, sample_period_s=dt, initial_quaternion_xyzw=random_unit_quaternion(rng))
    attitudes = Rotation.from_quat(q)
    step_rotation = (attitudes[:-1].inv() * attitudes[1:]).as_rotvec()
    np.testing.assert_allclose(step_rotation, rates * dt, atol=1e-13)
    composed = attitudes[0]
    for rotation_vector in rates * dt:
        composed = composed * Rotation.from_rotvec(rotation_vector)
    assert rotation_angle_between(q[-1], composed.as_quat()) < 1e-11


def test_euler_step_is_eq18_with_normalisation_every_step():
    rng = np.random.default_rng(5)
    rates = rng.normal(0.0, 4.0, (4000, 3))
    dt = 1e-3
    q = np.array([0.0, 0.0, 0.0, 1.0])
    literal = [q]
    for omega in rates:  # Eq. 18-19 as written: q += ½ Q(q) ω Δt, then normalise
        x, y, z, w = q
        big_q = np.array([[w, -z, y], [z, w, -x], [-y, x, w], [-x, -y, -z]])
        np.testing.assert_array_equal(left_product_matrices(q)[:, :3], big_q)
        q = q + 0.5 * big_q @ omega * dt
        q = q / np.linalg.norm(q)
        literal.append(q)
    fast = integrate_quaternion(rates, sample_period_s=dt, increment="euler")
    assert rotation_angle_between(fast, np.array(literal)).max() < 1e-12


def test_euler_step_error_is_second_order_and_exponential_step_is_exact():
    omega = np.array([0.0, 0.0, 5.0])
    errors = []
    for dt in (4e-3, 2e-3):
        n = round(2.0 / dt)
        q = integrate_quaternion(np.tile(omega, (n, 1)), sample_period_s=dt, increment="euler")
        errors.append(rotation_angle_between(q[-1], quaternion_from_rotation_vector(omega * 2.0)))
        exact = integrate_quaternion(np.tile(omega, (n, 1)), sample_period_s=dt)
        assert rotation_angle_between(exact[-1], quaternion_from_rotation_vector(omega * 2.0)) < 1e-12
    assert errors[0] > 1e-6
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


def test_coning_motion_matches_its_closed_form_with_second_order_error():
    half_cone, cone_rate, duration = 10 * DEG, 2 * math.pi * 2.0, 5.0
    errors = []
    for dt in (2e-3, 1e-3):
        n = round(duration / dt)
        midpoints = (np.arange(n) + 0.5) * dt
        rates = coning_body_rate(midpoints, half_cone, cone_rate)
        truth = coning_attitude(np.arange(n + 1) * dt, half_cone, cone_rate)
        estimate = integrate_quaternion(rates, sample_period_s=dt, initial_quaternion_xyzw=truth[0])
        errors.append(rotation_angle_between(estimate, truth).max())
    assert errors[1] < 2e-5  # the coning error of a one-sample update (rate held over the sample), ∝ Δt²
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.1)


def test_quaternion_stays_unit_over_ten_minutes_at_1khz():
    rng = np.random.default_rng(6)
    q = integrate_quaternion(rng.normal(0.0, 3.0, (600_000, 3)), sample_period_s=1e-3)
    assert np.abs(np.linalg.norm(q, axis=1) - 1.0).max() < 4e-15


def test_fast_integrator_agrees_with_exact_exponential_within_1e9_rad():
    rng = np.random.default_rng(7)
    t = np.arange(200_000) * 1e-3
    rates = np.column_stack([2.0 * np.sin(2 * math.pi * 2.3 * t), 1.5 * np.cos(2 * math.pi * 1.7 * t), 0.3 + 0.1 * np.sin(t)])
    rates += rng.normal(0.0, 0.2, rates.shape)
    fast = integrate_quaternion(rates, sample_period_s=1e-3)
    assert rotation_angle_between(fast, integrate_exponential_reference(rates, sample_period_s=1e-3)).max() < 1e-9


def test_direction_cosines_stay_orthonormal_over_a_long_run():
    rng = np.random.default_rng(8)
    dcm = integrate_direction_cosine(rng.normal(0.0, 3.0, (100_000, 3)), sample_period_s=1e-3)
    gram = np.einsum("nji,njk->nik", dcm, dcm)
    assert np.abs(gram - np.eye(3)).max() < 1e-12
    assert np.abs(np.linalg.det(dcm) - 1.0).max() < 1e-12


def test_direction_cosine_method_is_first_order_accurate():
    omega = np.array([1.0, 1.0, 1.0])  # three axes at once: Eq. 16's fixed order is then an approximation
    errors = []
    for dt in (2e-3, 1e-3):
        n = round(1.0 / dt)
        dcm = integrate_direction_cosine(np.tile(omega, (n, 1)), sample_period_s=dt)
        exact = dcm_from_quaternion(quaternion_from_rotation_vector(omega * 1.0))
        errors.append(np.linalg.norm(Rotation.from_matrix(exact.T @ dcm[-1]).as_rotvec()))
    assert errors[1] < 1e-3
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.05)


def test_figure_31_roll_then_yaw_gives_pitch_without_pitch_rotation():
    dt = 1e-3
    roll_then_yaw = np.zeros((2000, 3))
    roll_then_yaw[:1000, 0] = 45 * DEG  # step 1: roll 45° at 45 °/s about the body x axis
    roll_then_yaw[1000:, 2] = -90 * DEG  # step 2: yaw -90° at -90 °/s about the body z axis
    quaternion_rpy = euler_rpy_from_quaternion(integrate_quaternion(roll_then_yaw, sample_period_s=dt)) / DEG
    dcm_rpy = euler_rpy_from_dcm(integrate_direction_cosine(roll_then_yaw, sample_period_s=dt)) / DEG
    # Fig. 31's caption reads "R: 0, P: 45, Y: 90"; after a -90° yaw step the yaw is -90° (the sign is lost in the text)
    np.testing.assert_allclose(quaternion_rpy[-1], [0.0, 45.0, -90.0], atol=1e-9)
    np.testing.assert_allclose(dcm_rpy[-1], [0.0, 45.0, -90.0], atol=0.05)
    # The pitch gyro reads zero throughout, yet the pitch grows during the yaw step: body-fixed roll r then yaw y is
    # Rx(r) Rz(y), whose ZYX pitch is -asin(sin r sin y) (composed in the fixed frame, Rz(y) Rx(r), it would stay 0).
    t = np.arange(2001) * dt
    roll, yaw = 45 * DEG * np.minimum(t, 1.0), -90 * DEG * np.clip(t - 1.0, 0.0, None)
    pitch = -np.arcsin(np.sin(roll) * np.sin(yaw)) / DEG
    np.testing.assert_allclose(quaternion_rpy[:, 1], pitch, atol=1e-9)   # measured 4e-14 deg
    np.testing.assert_allclose(dcm_rpy[:, 1], pitch, atol=0.05)          # first order: measured 0.035 deg


def test_euler_angles_match_scipy_zyx_both_ways():
    rng = np.random.default_rng(9)
    q = Rotation.random(1000, random_state=10).as_quat()
    rpy = euler_rpy_from_quaternion(q)
    np.testing.assert_allclose(rpy, Rotation.from_quat(q).as_euler("ZYX")[:, ::-1], atol=1e-9)
    np.testing.assert_allclose(euler_rpy_from_dcm(dcm_from_quaternion(q)), rpy, atol=1e-9)
    np.testing.assert_allclose(dcm_from_quaternion(q), Rotation.from_quat(q).as_matrix(), atol=1e-12)
    angles = np.column_stack([rng.uniform(-3, 3, 50), rng.uniform(-1.5, 1.5, 50), rng.uniform(-3, 3, 50)])
    expected = Rotation.from_euler("ZYX", angles[:, ::-1]).as_quat()
    assert rotation_angle_between(quaternion_from_euler_rpy(angles), expected).max() < 1e-12


def test_cumulative_product_of_given_factors_matches_a_loop():
    rng = np.random.default_rng(11)
    factors = Rotation.random(40_000, random_state=12).as_quat()
    start = random_unit_quaternion(rng)
    expected = [start]
    for f in factors[:300]:
        expected.append(quaternion_multiply(expected[-1], f))
    products = cumulative_quaternion_product(start, factors)
    assert products.shape == (40_001, 4)
    assert rotation_angle_between(products[:301], np.array(expected)).max() < 1e-12


def test_bad_rates_are_refused():
    with pytest.raises(ValueError, match="shape"):
        integrate_quaternion(np.zeros((10, 2)), sample_period_s=1e-3)
    with pytest.raises(ValueError, match="NaN"):
        integrate_quaternion(np.full((10, 3), np.nan), sample_period_s=1e-3)
    with pytest.raises(ValueError, match="periods"):
        integrate_quaternion(np.zeros((10, 3)), sample_period_s=0.0)
    with pytest.raises(ValueError, match="increment"):
        integrate_quaternion(np.zeros((10, 3)), sample_period_s=1e-3, increment="rk4")
