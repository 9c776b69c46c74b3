"""Attitude integration benchmark: ten minutes of pronking-like body rates at 1 kHz (600 000 samples).

Prints the throughput of the fast quaternion integrator (rhex.estimation.integrators.integrate_quaternion),
of ahrs.filters.AngularRate in the same run (on a subset, per sample), their ratio, and the largest angle
between each and the exact exponential-map integration (integrate_exponential_reference), in rad; then the
throughput of the gyro-accelerometer Kalman filter (rhex.estimation.fusion.fuse) on the same rates, with the
specific force that gravity gives along the exact attitudes plus accelerometer noise (its first call, which
compiles the filter or loads numba's cache, is timed apart).

    python benchmarks/bench_attitude.py [--samples 600000] [--ahrs-samples 20000] [--repeats 5] [--seed 0]

Not a test: timings depend on the machine. Throughput is samples / best-of-repeats wall time.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from ahrs.filters import AngularRate

from rhex.estimation.fusion import FusionSettings, fuse
from rhex.estimation.integrators import integrate_exponential_reference, integrate_quaternion
from rhex.estimation.quaternions import dcm_from_quaternion, rotation_angle_between

SAMPLE_RATE_HZ = 1000.0
GRAVITY_M_S2 = 9.8062                  # Table 9
GYRO_NOISE_RAD_S = math.radians(0.05)  # per sample, as in pronking_body_rates
ACCEL_DENSITY_M_S2_PER_SQRT_HZ = 2e-3


def pronking_body_rates(samples: int, rng: np.random.Generator) -> np.ndarray:
    """Body rates (rad/s) shaped like pronking (ch. 4-5): hops near 2 Hz pitching the body about ±60 °/s,
    rolling about ±20 °/s, slow heading changes, a short kick at each touchdown, and gyro-like noise."""
    t = np.arange(samples) / SAMPLE_RATE_HZ
    hop_phase = 2 * math.pi * np.cumsum(2.0 + 0.2 * np.sin(2 * math.pi * t / 37.0)) / SAMPLE_RATE_HZ
    pitch = math.radians(60) * np.sin(hop_phase) + math.radians(15) * np.sin(2 * hop_phase + 0.4)
    roll = math.radians(20) * np.sin(hop_phase + 1.1) + math.radians(5) * np.sin(3 * hop_phase)
    yaw = np.cumsum(rng.normal(0.0, math.radians(0.3), samples))
    yaw = math.radians(10) * np.tanh(yaw / math.radians(10))
    touchdown = np.clip(np.cos(hop_phase), 0.97, None) - 0.97  # a short pulse once per hop
    kick = math.radians(150) / 0.03 * touchdown
    rates = np.column_stack([roll + 0.3 * kick, pitch + kick, yaw])
    return rates + rng.normal(0.0, math.radians(0.05), rates.shape)


def best_of(repeats: int, run) -> tuple[float, float, object]:
    """(best, median) wall time (s) and the last result."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=600_000, help="samples at 1 kHz (default 600000, ten minutes)")
    parser.add_argument("--ahrs-samples", type=int, default=20_000, help="subset given to ahrs AngularRate (default 20000)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats; the best counts (default 5)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    rates = pronking_body_rates(args.samples, np.random.default_rng(args.seed))
    period = 1.0 / SAMPLE_RATE_HZ
    initial_xyzw = np.array([0.0, 0.0, 0.0, 1.0])

    fast_best, fast_median, fast = best_of(args.repeats, lambda: integrate_quaternion(rates, sample_period_s=period))
    reference_start = time.perf_counter()
    exact = integrate_exponential_reference(rates, sample_period_s=period, initial_quaternion_xyzw=initial_xyzw)
    reference_time = time.perf_counter() - reference_start

    subset = rates[: args.ahrs_samples]
    # ahrs uses gyr[t] for the step into Q[t] and scalar-first quaternions; a leading zero row aligns it with
    # rhex's convention (rates[k] held over [t_k, t_k+1)), so its Q has N + 1 rows like ours.
    ahrs_input = np.vstack([np.zeros((1, 3)), subset])
    ahrs_best, ahrs_median, ahrs = best_of(
        max(1, args.repeats // 2), lambda: AngularRate(gyr=ahrs_input, frequency=SAMPLE_RATE_HZ, q0=[1.0, 0.0, 0.0, 0.0]).Q
    )
    ahrs_xyzw = np.asarray(ahrs)[:, [1, 2, 3, 0]]

    # Gravity seen in body axes along the exact attitudes, R(q)ᵀ g e_z, with white accelerometer noise.
    noise_rng = np.random.default_rng(args.seed + 1)
    force = dcm_from_quaternion(exact[:-1])[:, 2, :] * GRAVITY_M_S2
    force += noise_rng.normal(0.0, ACCEL_DENSITY_M_S2_PER_SQRT_HZ * math.sqrt(0.5 * SAMPLE_RATE_HZ), force.shape)
    fusion_settings = FusionSettings(gyro_noise_density_rad_s_per_sqrt_hz=GYRO_NOISE_RAD_S * math.sqrt(period),
                                     gyro_bias_walk_rad_s2_per_sqrt_hz=1e-5,
                                     accelerometer_noise_density_m_s2_per_sqrt_hz=ACCEL_DENSITY_M_S2_PER_SQRT_HZ,
                                     gravity_m_s2=GRAVITY_M_S2)
    first_start = time.perf_counter()
    fuse(rates[:2000], force[:2000], sample_period_s=period, settings=fusion_settings)
    fuse_first_call = time.perf_counter() - first_start
    fuse_best, fuse_median, fused = best_of(
        args.repeats, lambda: fuse(rates, force, sample_period_s=period, settings=fusion_settings)
    )
    fuse_error = float(rotation_angle_between(fused.attitude_xyzw, exact).max())

    fast_rate = args.samples / fast_best
    ahrs_rate = subset.shape[0] / ahrs_best
    fast_error = float(rotation_angle_between(fast, exact).max())
    ahrs_error = float(rotation_angle_between(ahrs_xyzw, exact[: subset.shape[0] + 1]).max())

    print(f"pronking-like body rates: {args.samples} samples at {SAMPLE_RATE_HZ:g} Hz ({args.samples / SAMPLE_RATE_HZ:g} s), seed {args.seed}")
    print(f"rhex integrate_quaternion (exponential): {fast_rate:12.4g} samples/s  (best of {args.repeats}; median {args.samples / fast_median:.4g})")
    print(f"ahrs AngularRate (closed form):          {ahrs_rate:12.4g} samples/s  (on {subset.shape[0]} samples; median {subset.shape[0] / ahrs_median:.4g})")
    print(f"ratio rhex / ahrs:                       {fast_rate / ahrs_rate:12.4g}")
    print(f"max angle vs exact exponential (rad):    rhex {fast_error:.3g} over {args.samples} samples; ahrs {ahrs_error:.3g} over {subset.shape[0]}")
    print(f"exact exponential reference (sequential): {args.samples / reference_time:11.4g} samples/s")
    print(f"max | |q| - 1 |, rhex:                   {float(np.abs(np.linalg.norm(fast, axis=1) - 1.0).max()):.3g}")
    print(f"rhex fuse (gyro + accelerometer Kalman): {args.samples / fuse_best:12.4g} samples/s  (best of {args.repeats}; median {args.samples / fuse_median:.4g}; first call on 2000 samples {fuse_first_call:.3g} s)")
    print(f"max angle fuse vs exact exponential (rad): {fuse_error:.3g} over {args.samples} samples; {int(fused.accepted.sum())} of {fused.accepted.size} gravity windows accepted")


if __name__ == "__main__":
    main()
