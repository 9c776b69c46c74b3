"""Gyro and accelerometer fused by an error-state Kalman filter: §3.8's "Kalman filtering" and "fusion ... with accelerometer data".

Quaternions are scalar last ``[x, y, z, w]``, body-to-navigation (as in
:mod:`rhex.estimation.quaternions`); the navigation frame's z axis points up.

State: the attitude q̂ (rotation matrix R̂) and the gyro bias b̂ (rad/s, body
axes); error state δx = [φ, δb] (6), with the true attitude exp(φ) ⊗ q̂ (φ in
navigation axes) and the true bias b̂ + δb. Each gyro sample ω (rad/s, held
over its period Δt, as for :func:`~rhex.estimation.integrators.integrate_quaternion`):

* q̂ ← q̂ ⊗ exp(½ (ω - b̂) Δt), exactly as the quaternion integrator of §3.4;
* P ← Φ P Φᵀ + Q, Φ = [[I, -Δt R̂], [0, I]] (R̂ at the sample's midpoint),
  Q = diag(q_θ Δt I, q_b Δt I): q_b the density of the bias random walk, and
  q_θ = N² + (ε |ω - b̂|)² τ_ε, N the gyro's white-noise density (its angle
  random walk) plus the scale-factor and nonlinearity error left in the
  rates, a fraction ε of the rate, taken as white over a correlation time
  τ_ε; a sample read within 1 % of the gyro's range may be saturated, and the
  rate beyond it is unknown: it adds (range·Δt)² to each attitude variance.

The error is kept in navigation axes, not body axes, so that heading and
tilt stay apart: φ_z is the heading error whatever the body does, and only
the bias couples them (R̂ δb). With a body-axis error the propagation
rotates the error by the measured rates, and their noise alone leaks the
large, unobservable heading variance into the tilt, which then "observes"
the vertical bias from noise.

The gravity measurement. A pronking robot's specific force is gravity only on
average: in flight it reads 0 g, in stance up to 3 g, and the samples that
happen to read 1 g are not gravity-aligned either (on the radial legs' 3D pronk,
even the samples within 5 % of g and 2° of the true vertical are biased
0.45° in pitch, and that bias grows to 3° with looser gates, because they
come from one part of the stance). Averaged over whole hops, though, the
specific force in the navigation frame is g·e_z plus the mean acceleration,
which is zero at a steady gait (0.03° over the same run's 1 s windows).
So the filter rotates every accelerometer sample into the navigation frame
with its current attitude and averages over a window (1 s here, five hops);
with the attitude error φ the window mean m̂ satisfies m̂ / g ≈ e_z + [e_z ×] φ,
so its horizontal part is the measurement: y = (m̂_x, m̂_y) / g = (-φ_y, φ_x),
H = rows 1-2 of [e_z ×].

Adaptive rejection and weighting, per window:

* the window is rejected when |m̂| departs from g by more than a gate: the
  robot is accelerating on average (starting, stopping, an impact the gait
  does not cancel, a fall);
* its noise is σ² = σ_n² + N² T/3 + (κ s)² + (v ω_z / g)²: the accelerometer
  noise averaged over the window, the gyro's angle random walk within it, a
  term growing with the within-window rms of the specific force s (in g; at
  rest s is the noise, pronking s ≈ 1 g), and one for a turn's centripetal
  acceleration, ω_z the mean yaw rate and v a pronking speed;
* the window is also rejected when its normalised innovation yᵀS⁻¹y exceeds
  a χ² gate; when the windows that pass the magnitude gate have failed it
  for several seconds with none accepted, the filter takes itself to have
  diverged (a saturated gyro, say) and adds |y|² to each tilt variance, so
  the next such window pulls it back.

With ``window_s`` equal to one sample period the same filter is the usual
per-sample one: the magnitude gate then rejects each stance impact and each
flight sample.

Yaw is unobservable: gravity carries no heading, and without a magnetometer
nothing else does. H has no heading column, and the gain is constrained as
well (the Joseph update keeps P consistent with the constrained gain): its
heading row is zeroed, and its bias rows lose their component along the
current vertical u = R̂ᵀ e_z (body axes). The bias about the vertical only
tilts the estimate through the estimate's own tilt error, so an
unconstrained filter would "observe" it from noise and walk it, and the
heading with it; constrained, a level robot leaves it alone, and a robot
whose attitude varies (a gait's pitching) corrects each body axis while it
is off the vertical. The filter's yaw therefore drifts as the gyro
integration's does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from rhex.estimation.quaternions import IDENTITY_XYZW, normalise_quaternions
from rhex.sensing.accelerometer import AccelerometerSpec
from rhex.sensing.gyro import GyroSpec

CHI2_2DOF_999 = 13.8155  # χ² with 2 degrees of freedom at p = 0.999: -2 ln(0.001)


@dataclass(frozen=True)
class FusionSettings:
    """The filter's noise model and gates, SI units."""

    gyro_noise_density_rad_s_per_sqrt_hz: float       # N
    gyro_bias_walk_rad_s2_per_sqrt_hz: float          # √q_b
    accelerometer_noise_density_m_s2_per_sqrt_hz: float
    gyro_range_rad_s: float = math.inf                # readings within 1 % of this may be saturated
    gravity_m_s2: float = 9.8062                      # Table 9
    rate_error_fraction: float = 0.01                 # chosen: ε, twice Table 4's best nonlinearity (0.5 % FS)
    rate_error_time_s: float = 0.1                    # chosen: τ_ε, half a hop of the Table 7 pronk
    window_s: float = 1.0                             # chosen: five hops of the Table 7 pronk (5.1-5.3 Hz) per gravity update
    dynamic_tilt_rad_per_g: float = 0.023             # chosen: κ, measured on the radial legs' 3D pronk: 1.3° rms at s = 0.97 g
                                                      # (the four-bar legs' pronk: 0.72-0.89° rms at s = 1.5 g, κ ≈ 0.010)
    turn_speed_m_s: float = 1.0                       # chosen: v, about Table 6's pronking speed 0.97 m/s
    magnitude_gate: float = 0.1                       # chosen: the 3D pronk's 1 s windows depart at most 6.8 % from g
                                                      # (radial legs; 3.4 % on the four-bar legs)
    innovation_gate: float = CHI2_2DOF_999            # chosen: reject one window in a thousand when the model holds
    divergence_s: float = 3.0                         # chosen: 3 s of steady windows all χ²-rejected mean divergence
    initial_attitude_std_rad: float = 0.01            # chosen: the known starting orientation (§3.7) to about 0.6°
    initial_bias_std_rad_s: float = 0.001             # chosen default; the trial harness passes the rest average's error

    @classmethod
    def for_sensors(cls, gyro: GyroSpec, accelerometer: AccelerometerSpec, **overrides: float) -> FusionSettings:
        """Noise densities from the data sheets; the bias walk from the gyro's Gauss-Markov wander, √(2σ²/τ)."""
        walk = math.sqrt(2.0 * gyro.bias_instability_rad_s**2 / gyro.bias_correlation_time_s)
        return cls(
            gyro_noise_density_rad_s_per_sqrt_hz=gyro.angle_random_walk_rad_s_per_sqrt_hz,
            gyro_bias_walk_rad_s2_per_sqrt_hz=walk,
            gyro_range_rad_s=gyro.input_range_rad_s,
            accelerometer_noise_density_m_s2_per_sqrt_hz=accelerometer.noise_density_m_s2_per_sqrt_hz,
            **overrides,
        )


@dataclass(frozen=True, eq=False)
class FusionResult:
    """Filter output: N + 1 attitudes and biases (the initial ones first), and one row per gravity window."""

    attitude_xyzw: NDArray[np.float64] = field(repr=False)        # (N + 1, 4), scalar last, body-to-nav
    gyro_bias_rad_s: NDArray[np.float64] = field(repr=False)      # (N + 1, 3), body axes
    attitude_variance_nav_rad2: NDArray[np.float64] = field(repr=False)  # (N + 1, 3): attitude error variance about nav x, y, z
    window_end: NDArray[np.int64] = field(repr=False)             # (M,) sample count at each window's end
    accepted: NDArray[np.bool_] = field(repr=False)               # (M,) the window's gravity update was applied

    @property
    def acceptance(self) -> float:
        """Fraction of gravity windows applied."""
        return float(self.accepted.mean()) if self.accepted.size else 0.0


def fuse(
    gyro_rate_rad_s: ArrayLike,
    specific_force_m_s2: ArrayLike,
    *,
    sample_period_s: float,
    settings: FusionSettings,
    initial_quaternion_xyzw: ArrayLike = IDENTITY_XYZW,
    initial_bias_rad_s: ArrayLike = (0.0, 0.0, 0.0),
) -> FusionResult:
    """Run the filter over corrected gyro rates (N x 3, rad/s) and accelerometer samples (N x 3, m/s², same instants).

    Row k of both is the sample over [t_k, t_(k+1)); the attitude rows are t_0 … t_N, scalar last.
    Compiled with numba: ten minutes at 1 kHz take about 0.2 s here.
    """
    rates = np.ascontiguousarray(gyro_rate_rad_s, dtype=float)
    force = np.ascontiguousarray(specific_force_m_s2, dtype=float)
    if rates.ndim != 2 or rates.shape[1] != 3 or force.shape != rates.shape:
        raise ValueError(f"gyro rates and specific force must both be (N, 3), got {rates.shape} and {force.shape}")
    if not (np.all(np.isfinite(rates)) and np.all(np.isfinite(force))):
        raise ValueError("gyro rates or specific force contain NaN or infinite values")
    if not (math.isfinite(sample_period_s) and sample_period_s > 0):
        raise ValueError(f"sample period must be > 0 s, got {sample_period_s}")
    s = settings
    window = max(1, round(s.window_s / sample_period_s))
    p0 = np.diag([s.initial_attitude_std_rad**2] * 3 + [s.initial_bias_std_rad_s**2] * 3)
    gyro_var = s.gyro_noise_density_rad_s_per_sqrt_hz**2
    # One-sided density D, white to Nyquist: per-sample variance D²/(2Δt), averaged over the window, in g.
    noise_var = s.accelerometer_noise_density_m_s2_per_sqrt_hz**2 / (2.0 * sample_period_s * window) / s.gravity_m_s2**2
    floor_var = noise_var + gyro_var * window * sample_period_s / 3.0
    divergence_windows = max(1, round(s.divergence_s / (window * sample_period_s)))
    out = _eskf(
        rates, force, sample_period_s, normalise_quaternions(initial_quaternion_xyzw),
        np.asarray(initial_bias_rad_s, dtype=float).reshape(3), p0, gyro_var, s.rate_error_fraction**2 * s.rate_error_time_s,
        0.99 * s.gyro_range_rad_s, s.gyro_bias_walk_rad_s2_per_sqrt_hz**2, floor_var, s.gravity_m_s2, window,
        s.dynamic_tilt_rad_per_g, s.turn_speed_m_s, s.magnitude_gate, s.innovation_gate, divergence_windows,
    )
    attitude, bias, pdiag, ends, accepted = out
    return FusionResult(attitude_xyzw=attitude, gyro_bias_rad_s=bias, attitude_variance_nav_rad2=pdiag[:, :3],
                        window_end=ends, accepted=accepted)


@njit(cache=True)
def _dcm(q: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """Body-to-nav rotation matrix of ``[x, y, z, w]`` into ``out``."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - z * w)
    out[0, 2] = 2.0 * (x * z + y * w)
    out[1, 0] = 2.0 * (x * y + z * w)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - x * w)
    out[2, 0] = 2.0 * (x * z - y * w)
    out[2, 1] = 2.0 * (y * z + x * w)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def _rotate(q: NDArray[np.float64], rx: float, ry: float, rz: float, left: bool) -> None:
    """q ← q ⊗ exp(½ r) (``left`` False: r in body axes) or exp(½ r) ⊗ q (True: r in navigation axes), normalised."""
    half = 0.5 * math.sqrt(rx * rx + ry * ry + rz * rz)
    sinc = math.sin(half) / half if half > 1e-12 else 1.0 - half * half / 6.0
    bx, by, bz, bw = 0.5 * rx * sinc, 0.5 * ry * sinc, 0.5 * rz * sinc, math.cos(half)
    x, y, z, w = q[0], q[1], q[2], q[3]
    if left:
        x, y, z, w, bx, by, bz, bw = bx, by, bz, bw, x, y, z, w
    nx = w * bx + x * bw + y * bz - z * by
    ny = w * by - x * bz + y * bw + z * bx
    nz = w * bz + x * by - y * bx + z * bw
    nw = w * bw - x * bx - y * by - z * bz
    norm = math.sqrt(nx * nx + ny * ny + nz * nz + nw * nw)
    q[0], q[1], q[2], q[3] = nx / norm, ny / norm, nz / norm, nw / norm


@njit(cache=True)
def _eskf(rates, force, dt, q0, b0, p0, gyro_var, rate_error_var, rail, bias_var, floor_var, g, window, kappa, turn_speed,
          magnitude_gate, chi2_gate, divergence_windows):
    n = rates.shape[0]
    windows = n // window
    attitude = np.empty((n + 1, 4))
    bias_out = np.empty((n + 1, 3))
    pdiag = np.empty((n + 1, 6))
    ends = np.empty(windows, dtype=np.int64)
    accepted = np.zeros(windows, dtype=np.bool_)
    q = q0.copy()
    b = b0.copy()
    p = p0.copy()
    rot = np.empty((3, 3))
    rot_next = np.empty((3, 3))
    mid = np.empty((3, 3))
    rd = np.empty((3, 3))
    tmp = np.empty((6, 6))
    kgain = np.empty((6, 2))
    ikh = np.empty((6, 6))
    _dcm(q, rot)
    attitude[0] = q
    bias_out[0] = b
    for i in range(6):
        pdiag[0, i] = p[i, i]
    sum_f = np.zeros(3)
    sum_f2 = 0.0
    sum_yaw_rate = 0.0
    count = 0
    w_done = 0
    rejected_in_row = 0
    saturated_var = (rail / 0.99 * dt) ** 2 if math.isfinite(rail) else 0.0
    for k in range(n):
        wx = rates[k, 0] - b[0]
        wy = rates[k, 1] - b[1]
        wz = rates[k, 2] - b[2]
        angle_var = (gyro_var + rate_error_var * (wx * wx + wy * wy + wz * wz)) * dt
        if max(abs(rates[k, 0]), abs(rates[k, 1]), abs(rates[k, 2])) >= rail:
            angle_var += saturated_var
        _rotate(q, wx * dt, wy * dt, wz * dt, False)
        _dcm(q, rot_next)
        for i in range(3):
            for j in range(3):
                mid[i, j] = 0.5 * (rot[i, j] + rot_next[i, j])
        # P ← Φ P Φᵀ + Q, Φ = [[I, -Δt R̂], [0, I]], by blocks A (φφ), B (φb), D (bb):
        # A ← A - Δt (B R̂ᵀ + R̂ Bᵀ) + Δt² R̂ D R̂ᵀ,  B ← B - Δt R̂ D.
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for m in range(3):
                    acc += mid[i, m] * p[3 + m, 3 + j]
                rd[i, j] = acc                                   # R̂ D
        for i in range(3):
            for j in range(3):
                br = 0.0
                rdr = 0.0
                for m in range(3):
                    br += p[i, 3 + m] * mid[j, m]                # (B R̂ᵀ)_ij
                    rdr += rd[i, m] * mid[j, m]                  # (R̂ D R̂ᵀ)_ij
                tmp[i, j] = br
                tmp[3 + i, 3 + j] = rdr
        for i in range(3):
            for j in range(3):
                p[i, j] += -dt * (tmp[i, j] + tmp[j, i]) + dt * dt * tmp[3 + i, 3 + j]
        for i in range(3):
            for j in range(3):
                top_right = p[i, 3 + j] - dt * rd[i, j]
                p[i, 3 + j] = top_right
                p[3 + j, i] = top_right
            p[i, i] += angle_var
            p[3 + i, 3 + i] += bias_var * dt
        # Accumulate the specific force in the navigation frame at the sample's midpoint attitude.
        fx, fy, fz = force[k, 0], force[k, 1], force[k, 2]
        f2 = 0.0
        for i in range(3):
            fn = mid[i, 0] * fx + mid[i, 1] * fy + mid[i, 2] * fz
            sum_f[i] += fn
            f2 += fn * fn
        sum_f2 += f2
        sum_yaw_rate += abs(rot_next[2, 0] * wx + rot_next[2, 1] * wy + rot_next[2, 2] * wz)
        count += 1
        for i in range(3):
            for j in range(3):
                rot[i, j] = rot_next[i, j]
        if count == window:
            mx, my, mz = sum_f[0] / count, sum_f[1] / count, sum_f[2] / count
            spread2 = max(sum_f2 / count - (mx * mx + my * my + mz * mz), 0.0) / (g * g)
            yaw_rate = sum_yaw_rate / count
            deviation = math.sqrt(mx * mx + my * my + mz * mz) / g - 1.0
            var = floor_var + kappa * kappa * spread2 + (turn_speed * yaw_rate / g) ** 2
            y0, y1 = mx / g, my / g
            # H = rows 1-2 of [e_z ×]: y0 = -φ_y, y1 = φ_x; so P Hᵀ = (-P[:, 1], P[:, 0]).
            for i in range(6):
                kgain[i, 0] = -p[i, 1]
                kgain[i, 1] = p[i, 0]
            s00 = p[1, 1] + var
            s01 = -p[1, 0]
            s11 = p[0, 0] + var
            det = s00 * s11 - s01 * s01
            i00, i01, i11 = s11 / det, -s01 / det, s00 / det
            chi2 = y0 * (i00 * y0 + i01 * y1) + y1 * (i01 * y0 + i11 * y1)
            steady = abs(deviation) <= magnitude_gate
            ok = steady and chi2 <= chi2_gate
            if ok:
                rejected_in_row = 0
            elif steady:
                rejected_in_row += 1
            if rejected_in_row >= divergence_windows:
                p[0, 0] += y0 * y0 + y1 * y1
                p[1, 1] += y0 * y0 + y1 * y1
                rejected_in_row = 0
            ends[w_done] = k + 1
            accepted[w_done] = ok
            w_done += 1
            if ok:
                for i in range(6):   # K = P Hᵀ S⁻¹
                    a0, a1 = kgain[i, 0], kgain[i, 1]
                    kgain[i, 0] = a0 * i00 + a1 * i01
                    kgain[i, 1] = a0 * i01 + a1 * i11
                kgain[2, 0] = 0.0    # the heading row: gravity never moves yaw
                kgain[2, 1] = 0.0
                # Nor the bias about the vertical, u = R̂ᵀ e_z (body axes): remove u uᵀ from the bias rows.
                ux, uy, uz = rot[2, 0], rot[2, 1], rot[2, 2]
                for col in range(2):
                    along = ux * kgain[3, col] + uy * kgain[4, col] + uz * kgain[5, col]
                    kgain[3, col] -= along * ux
                    kgain[4, col] -= along * uy
                    kgain[5, col] -= along * uz
                dpx = kgain[0, 0] * y0 + kgain[0, 1] * y1
                dpy = kgain[1, 0] * y0 + kgain[1, 1] * y1
                for i in range(3):
                    b[i] += kgain[3 + i, 0] * y0 + kgain[3 + i, 1] * y1
                _rotate(q, dpx, dpy, 0.0, True)
                _dcm(q, rot)
                # Joseph form: P ← (I - K H) P (I - K H)ᵀ + σ² K Kᵀ, valid for the modified gain; K H has columns 0, 1 only.
                for i in range(6):
                    for j in range(6):
                        ikh[i, j] = 1.0 if i == j else 0.0
                    ikh[i, 0] -= kgain[i, 1]
                    ikh[i, 1] += kgain[i, 0]
                for i in range(6):
                    for j in range(6):
                        acc = 0.0
                        for m in range(6):
                            acc += ikh[i, m] * p[m, j]
                        tmp[i, j] = acc
                for i in range(6):
                    for j in range(i, 6):
                        acc = 0.0
                        for m in range(6):
                            acc += tmp[i, m] * ikh[j, m]
                        acc += var * (kgain[i, 0] * kgain[j, 0] + kgain[i, 1] * kgain[j, 1])
                        p[i, j] = acc
                        p[j, i] = acc
            sum_f[:] = 0.0
            sum_f2 = 0.0
            sum_yaw_rate = 0.0
            count = 0
        attitude[k + 1] = q
        bias_out[k + 1] = b
        for i in range(6):
            pdiag[k + 1, i] = p[i, i]
    return attitude, bias_out, pdiag, ends, accepted
