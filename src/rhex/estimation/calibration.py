"""§3.6's nonlinearity calibration: from rotary-stage logs to a degree-5 error polynomial per axis.

For each axis, on the decoupled gyro rate (§3.5) and the encoder's rate:

1a. the time shift that best correlates gyro and encoder rates (cross-correlation,
    refined between samples by a parabola; the thesis found 11 ms) is removed;
1b. samples near rapid rate changes are removed;
1c. both rates are low-passed by a Butterworth filter at f_c = 50 Hz, run forward
    and backward (zero phase);
2.  the error, gyro minus encoder rate, is fitted as a degree-5 polynomial of
    the gyro rate (numpy's ``Polynomial.fit``, the counterpart of MATLAB's polyfit).

The filter runs on the whole record and the removal in 1b is applied to its
output: filtering a record with gaps would put filter transients at every gap,
and the removal margin already covers the filter's settling near each change.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import NDArray
from scipy import ndimage, signal

from rhex.estimation.calibration_file import AxisFit, GyroCalibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.sensing.gyro import DEG


@dataclass(frozen=True)
class CalibrationSettings:
    """Pipeline settings, SI units; §3.6's where it gives them, else chosen."""

    lowpass_cutoff_hz: float = 50.0                 # §3.6 "Butterworth filter, f_c = 50 Hz"
    lowpass_order: int = 4                          # chosen (§3.6 gives none); doubled by the forward-backward pass
    polynomial_degree: int = 5                      # §3.6 "degree-5 polynomial"
    max_time_shift_s: float = 0.05                  # chosen: the cross-correlation search, ± this
    shift_smoothing_cutoff_hz: float = 10.0         # chosen: smoothing before the rates of change are correlated
    change_cutoff_hz: float = 5.0                   # chosen: smoothing of the encoder rate before looking for changes
    max_rate_change_rad_s2: float = 50.0 * DEG      # chosen: faster changes than this count as "rapid"
    change_margin_s: float = 0.15                   # chosen: samples this close to a rapid change are removed
    saturation_fraction: float = 0.98               # chosen: samples reported above this fraction of the range are removed


class StageSweep(Protocol):
    """What the fit reads of one rotary-stage sweep (§3.6), one row per sample: the gyro's raw outputs (N, 3), the encoder angle."""

    stage_axis: int                              # gyro axis on the spin axis: 0 x, 1 y, 2 z
    time_s: NDArray[np.float64]
    gyro_rate_rad_s: NDArray[np.float64]
    encoder_angle_rad: NDArray[np.float64]
    temperature_c: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class AxisResiduals:
    """Fig. 34's data for one axis over the samples fitted (rad/s): error against the gyro rate, before and after."""

    axis: int
    gyro_rate_rad_s: NDArray[np.float64] = field(repr=False)
    error_before_rad_s: NDArray[np.float64] = field(repr=False)
    error_after_rad_s: NDArray[np.float64] = field(repr=False)


def estimate_time_shift(
    reported: NDArray[np.float64],
    reference: NDArray[np.float64],
    *,
    sample_period_s: float,
    max_shift_s: float,
    smoothing_cutoff_hz: float,
) -> float:
    """Delay (s) of ``reported`` behind ``reference`` that maximises their cross-correlation (§3.6 step 1a).

    The rates are smoothed (zero phase, so without shifting them) and their
    rates of change are correlated: on a staircase sweep the correlation of the
    rates themselves is seconds wide and its peak poorly placed, while that of
    their changes peaks at the same lag and is as narrow as the ramps. The
    peak is refined between samples by a parabola through its three top values.
    """
    smoothing = dict(sample_period_s=sample_period_s, cutoff_hz=smoothing_cutoff_hz, order=2)
    a = np.gradient(zero_phase_lowpass(reported, **smoothing))
    b = np.gradient(zero_phase_lowpass(reference, **smoothing))
    correlation = signal.correlate(a, b, mode="full", method="fft")
    lags = signal.correlation_lags(a.size, b.size, mode="full")
    window = np.abs(lags) <= round(max_shift_s / sample_period_s)
    correlation, lags = correlation[window], lags[window]
    best = int(np.argmax(correlation))
    if best in (0, correlation.size - 1):
        raise ValueError(f"no correlation peak within ±{max_shift_s} s")
    before, peak, after = correlation[best - 1 : best + 2]
    offset = 0.5 * (before - after) / (before - 2.0 * peak + after)
    return float((lags[best] + offset) * sample_period_s)


def zero_phase_lowpass(values: NDArray[np.float64], *, sample_period_s: float, cutoff_hz: float, order: int) -> NDArray[np.float64]:
    """Butterworth low-pass run forward and backward (§3.6 step 1c)."""
    sections = signal.butter(order, cutoff_hz, fs=1.0 / sample_period_s, output="sos")
    return signal.sosfiltfilt(sections, values)


def steady_samples(reference_rate: NDArray[np.float64], *, sample_period_s: float, settings: CalibrationSettings) -> NDArray[np.bool_]:
    """True where the rate is not near a rapid change (§3.6 step 1b)."""
    smooth = zero_phase_lowpass(reference_rate, sample_period_s=sample_period_s, cutoff_hz=settings.change_cutoff_hz, order=2)
    rapid = np.abs(np.gradient(smooth, sample_period_s)) > settings.max_rate_change_rad_s2
    margin = round(settings.change_margin_s / sample_period_s)
    return ~ndimage.maximum_filter1d(rapid, size=2 * margin + 1)


def _rms(values: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def fit_axis(
    log: StageSweep, *, decoupling_matrix: NDArray[np.float64], full_scale_rad_s: float, settings: CalibrationSettings
) -> tuple[AxisFit, AxisResiduals]:
    """Run §3.6's pipeline on one sweep about ``log.stage_axis``."""
    time = log.time_s
    period = float(np.median(np.diff(time)))
    axis = log.stage_axis
    reported = GyroInterface(decoupling_matrix=decoupling_matrix).decouple(log.gyro_rate_rad_s)[:, axis]
    reference = np.gradient(log.encoder_angle_rad, time)
    shift = estimate_time_shift(
        reported,
        reference,
        sample_period_s=period,
        max_shift_s=settings.max_time_shift_s,
        smoothing_cutoff_hz=settings.shift_smoothing_cutoff_hz,
    )
    aligned = np.interp(time + shift, time, reported)

    filter_args = dict(sample_period_s=period, cutoff_hz=settings.lowpass_cutoff_hz, order=settings.lowpass_order)
    gyro_rate = zero_phase_lowpass(aligned, **filter_args)
    true_rate = zero_phase_lowpass(reference, **filter_args)

    keep = steady_samples(reference, sample_period_s=period, settings=settings)
    keep &= (time + shift <= time[-1]) & (time + shift >= time[0])
    keep &= np.abs(gyro_rate) < settings.saturation_fraction * full_scale_rad_s
    edge = round(settings.change_margin_s / period)
    keep[:edge] = keep[-edge:] = False
    if np.count_nonzero(keep) <= 10 * (settings.polynomial_degree + 1):
        raise ValueError(f"only {np.count_nonzero(keep)} steady samples on axis {axis}; the sweep is too short or too rough")

    x = gyro_rate[keep]
    error = x - true_rate[keep]
    fitted = Polynomial.fit(x, error, settings.polynomial_degree).convert()
    coefficients = np.zeros(settings.polynomial_degree + 1)
    coefficients[: fitted.coef.size] = fitted.coef
    remaining = error - fitted(x)
    fit = AxisFit(
        axis=axis,
        error_polynomial=tuple(coefficients.tolist()),
        time_shift_s=shift,
        samples_fitted=int(x.size),
        residual_before_rms_rad_s=_rms(error),
        residual_before_max_rad_s=float(np.max(np.abs(error))),
        residual_after_rms_rad_s=_rms(remaining),
        residual_after_max_rad_s=float(np.max(np.abs(remaining))),
    )
    return fit, AxisResiduals(axis=axis, gyro_rate_rad_s=x, error_before_rad_s=error, error_after_rad_s=remaining)


def fit_calibration(
    sweeps: Sequence[StageSweep],
    *,
    gyro: str,
    unit_seed: int,
    decoupling_matrix: NDArray[np.float64],
    full_scale_rad_s: float,
    settings: CalibrationSettings = CalibrationSettings(),
) -> tuple[GyroCalibration, tuple[AxisResiduals, AxisResiduals, AxisResiduals]]:
    """Fit each of one sweep per axis, in the order x, y, z (§3.6), into the calibration of unit ``unit_seed`` of ``gyro``."""
    if [sweep.stage_axis for sweep in sweeps] != [0, 1, 2]:
        raise ValueError(f"need one sweep per axis in the order x, y, z, got axes {[sweep.stage_axis for sweep in sweeps]}")
    fits, residuals = zip(
        *(fit_axis(sweep, decoupling_matrix=decoupling_matrix, full_scale_rad_s=full_scale_rad_s, settings=settings) for sweep in sweeps)
    )
    temperature = np.concatenate([sweep.temperature_c for sweep in sweeps])
    calibration = GyroCalibration(
        gyro=gyro,
        unit_seed=unit_seed,
        decoupling_matrix=decoupling_matrix,
        axes=(fits[0], fits[1], fits[2]),
        temperature_c=(float(temperature.mean()), float(temperature.min()), float(temperature.max())),
    )
    return calibration, (residuals[0], residuals[1], residuals[2])
