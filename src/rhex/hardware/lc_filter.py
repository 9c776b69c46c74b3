"""Ripple current and zero-torque power of the PWM drive, LC filter and motor (thesis §2.4).

The circuit (thesis Figure 18; the figure itself is missing from the text, so the
usual arrangement is assumed): the bridge output v(t) drives, through the bridge's
series resistance R_s, a filter inductor L_f; the filter capacitor C (with series
resistance ESR) sits across the motor terminals; the motor is L_m in series with
R_m. L_f is the total series inductance of the differential loop (one inductor per
leg counts as their sum). Without a filter the bridge drives the motor directly.
States are x = [i_f, v_C, i_m] (or x = [i_m] without a filter):

    L_f di_f/dt = v - R_s i_f - v_n,   C dv_C/dt = i_f - i_m,   L_m di_m/dt = v_n - R_m i_m,
    v_n = v_C + ESR (i_f - i_m).

For piecewise-constant v the solution on each piece is x(s) = x_ss + e^{As}(x_0 - x_ss)
with x_ss = -A^{-1} B v. Composing the pieces of one carrier period gives the
periodic steady state exactly, and the period integrals of x and x xᵀ (hence means,
RMS values and dissipation) follow from one matrix exponential and one Lyapunov
equation per piece; nothing is time-stepped.

Model against measurement (Table 2 and Figure 17, 24 V, d = 0). With datasheet
values the model gives 0.29 A RMS (1.0 A peak-to-peak) ripple and 0.11 W in the
bare motor, against 1.0 A RMS and 14.2 W measured: at 100 kHz the motor is not
120 µH + 1.3 Ω (values from near DC / 1 kHz). Eddy currents in the iron return path
and magnet and skin/proximity effect in the winding lower its inductance and raise
its resistance; a motor of 25.8 µH and 14.2 Ω at the carrier reproduces 1.0 A RMS
and 14.2 W (supply 14.65 W = 610 mA, the rest of the measured 735 mA being the
SA60's own draw). With filters the model's motor ripple falls as 1/L_f, as measured
(7.9 → 4.2 mA for 10 → 20 µH, model 3.3 → 1.7 mA); the measured values are about
2.4 times the model's, which the lower motor impedance at 100 kHz (the fitted motor
above gives 11.7 and 5.8 mA), capacitor ESR/ESL and probe noise at the mA level may all
contribute. With its datasheet 25 µH the Miller filter comes out *better* than 10 µH
(1.3 mA); the measured order (Miller 17 mA > 10 µH 7.9 mA) needs the Miller part to be
about 4.7 µH at 100 kHz and high current, which matches the thesis's own explanation
("actual inductance ... at 100 kHz and at high current was probably much lower than
the value given by its datasheet, which was measured at 1 kHz", §2.4, Component
Selection), though at 4.7 µH the model's supply draw would be about 1 A, far
above the 165 mA measured, so no single inductance fits both Miller columns.
With a filter the supply draw comes mostly from the inductor's triangular ripple
current through the bridge resistance, not from the motor (model: 229, 57, 36 mA
for 10, 20, 25 µH, without the SA60's own draw; measured 197, 99, 165 mA).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from rhex.hardware._checks import require_non_negative, require_positive
from rhex.hardware.pwm import CARRIER_FREQUENCY_HZ, Modulation, switching_segments

MOTOR_INDUCTANCE_H = 120e-6
"""Maxon RE118751 winding inductance, 120 µH (§2.4, Eq. 11)."""

MOTOR_RESISTANCE_OHM = 1.3
"""RE118751 winding resistance, 1.3 Ω (§2.4, Eq. 11). Table 1 gives 1.33 Ω; 1.3 Ω is
the value §2.4 uses and the one that reproduces Eq. 11's 1724 Hz."""

BRIDGE_RESISTANCE_OHM = 0.45
"""SA60 bridge (two conducting MOSFETs) series resistance R_apex, 0.45 Ω (Table 1)."""

FILTER_CAPACITANCE_F = 22e-6
"""Filter capacitor, 22 µF non-polar (§2.4, Eq. 12). Also used for the Panasonic
filters (the thesis gives no value there): the test swapped only the inductor, and
2 × 8.2 µH with 22 µF gives 8.38 kHz, the 8.4 kHz corner of §2.2."""

MILLER_INDUCTANCE_H = 25e-6
"""J. W. Miller 6706 toroid, 25 µH datasheet value at 1 kHz (§2.4, Eq. 12)."""

PANASONIC_INDUCTANCE_H = 10e-6
"""Panasonic ETQ-P6F8R2HFA, 10 µH as stated in §2.4 and Table 2 (its part code "8R2"
normally denotes 8.2 µH; the thesis's 10 µH is kept)."""


@dataclass(frozen=True)
class MotorLoad:
    """Series R-L model of the motor winding (back-EMF is zero at stall/zero speed)."""

    inductance: float = MOTOR_INDUCTANCE_H
    resistance: float = MOTOR_RESISTANCE_OHM

    def __post_init__(self) -> None:
        require_positive("motor inductance", self.inductance, "H")
        require_positive("motor resistance", self.resistance, "ohm")


@dataclass(frozen=True)
class LCFilter:
    """Second-order low-pass filter: series inductor, shunt capacitor across the motor (Figure 18)."""

    inductance: float
    capacitance: float = FILTER_CAPACITANCE_F
    capacitor_esr: float = 0.0

    def __post_init__(self) -> None:
        require_positive("filter inductance", self.inductance, "H")
        require_positive("filter capacitance", self.capacitance, "F")
        require_non_negative("capacitor ESR", self.capacitor_esr, "ohm")


def motor_corner_frequency(motor: MotorLoad) -> float:
    """L/R corner of the winding, R/(2πL) (Eq. 11: 120 µH, 1.3 Ω → 1724 Hz)."""
    return motor.resistance / (2.0 * math.pi * motor.inductance)


def lc_corner_frequency(lc_filter: LCFilter) -> float:
    """LC filter corner, 1/(2π sqrt(LC)) (Eq. 12: 25 µH, 22 µF → 6786 Hz).

    §2.2 quotes 8.4 kHz for the filter; Eq. 12 is the design calculation for the
    Miller filter and is used here (8.4 kHz matches the later 2 × 8.2 µH filter).
    """
    return 1.0 / (2.0 * math.pi * math.sqrt(lc_filter.inductance * lc_filter.capacitance))


def square_wave_ripple_peak_to_peak(*, amplitude: float, period: float, inductance: float, resistance: float) -> float:
    """Closed-form peak-to-peak current of a symmetric ±V square wave into series R-L.

    In steady state the current rises for T/2 towards +V/R and falls for T/2 towards
    -V/R between ±I_p; with x = exp(-RT/(2L)), I_p = (V/R)(1 - x)/(1 + x), so the
    ripple is 2 I_p = 2 (V/R) tanh(RT/(4L)).
    """
    return 2.0 * amplitude / resistance * math.tanh(resistance * period / (4.0 * inductance))


@dataclass(frozen=True)
class SteadyState:
    """Periodic steady state over one carrier period; currents in A, powers in W.

    ``time``, ``motor_current`` and ``source_current`` hold the sampled
    waveform of one period (for plots such as thesis Figures 17 and 19).
    """

    period: float
    motor_current_mean: float
    motor_current_rms: float
    motor_ripple_rms: float
    motor_ripple_peak_to_peak: float
    source_current_rms: float
    source_ripple_rms: float
    motor_power: float
    bridge_power: float
    capacitor_power: float
    supply_power: float
    time: NDArray[np.float64]
    motor_current: NDArray[np.float64]
    source_current: NDArray[np.float64]


def _state_space(
    motor: MotorLoad, lc_filter: LCFilter | None, source_resistance: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Matrices A, B of x' = A x + B v; the source current is x[0], the motor current x[-1]."""
    lm, rm = motor.inductance, motor.resistance
    if lc_filter is None:
        return np.array([[-(source_resistance + rm) / lm]]), np.array([1.0 / lm])
    lf, c, esr = lc_filter.inductance, lc_filter.capacitance, lc_filter.capacitor_esr
    a = np.array(
        [
            [-(source_resistance + esr) / lf, -1.0 / lf, esr / lf],
            [1.0 / c, 0.0, -1.0 / c],
            [esr / lm, 1.0 / lm, -(esr + rm) / lm],
        ]
    )
    return a, np.array([1.0 / lf, 0.0, 0.0])


def periodic_steady_state(
    segments: tuple[tuple[float, float], ...],
    *,
    motor: MotorLoad,
    lc_filter: LCFilter | None = None,
    source_resistance: float = BRIDGE_RESISTANCE_OHM,
    samples_per_segment: int = 101,
) -> SteadyState:
    """Exact periodic steady state of the drive circuit under a piecewise-constant voltage.

    ``segments`` is one period as ``(voltage V, duration s)`` pieces (see
    :func:`rhex.hardware.pwm.switching_segments`). Means, RMS values and powers are
    exact period integrals; the returned waveform is sampled at ``samples_per_segment``
    points per piece and the peak-to-peak ripple is taken from it (exact at the
    switching instants, where an R-L current has its extremes).
    """
    source_resistance = require_non_negative("source resistance", source_resistance, "ohm")
    if not segments or samples_per_segment < 2:
        raise ValueError("need at least one (voltage, duration) piece and two samples per piece")
    a, b = _state_space(motor, lc_filter, source_resistance)
    n = a.shape[0]
    eye = np.eye(n)
    pieces = []
    for voltage, duration in segments:
        x_forced = -np.linalg.solve(a, b * voltage)
        pieces.append((voltage, duration, x_forced, scipy.linalg.expm(a * duration)))

    # x_end = Φ x_start + (I - Φ) x_ss on each piece; solve x_0 = M x_0 + G.
    m, g = eye, np.zeros(n)
    for _, _, x_forced, phi in pieces:
        m, g = phi @ m, phi @ g + (eye - phi) @ x_forced
    x_start = np.linalg.solve(eye - m, g)

    period = sum(duration for _, duration, _, _ in pieces)
    first = np.zeros(n)  # ∫ x dt over the period
    second = np.zeros((n, n))  # ∫ x xᵀ dt over the period
    supply_energy = 0.0
    times, states = [], []
    t0 = 0.0
    for voltage, duration, x_forced, phi in pieces:
        delta = x_start - x_forced
        transient_integral = np.linalg.solve(a, (phi - eye) @ delta)  # ∫ e^{As} δ ds
        delta_end = phi @ delta
        # ∫ e^{As} δδᵀ e^{Aᵀs} ds solves A W + W Aᵀ = e^{AT}δδᵀe^{AᵀT} - δδᵀ.
        w = scipy.linalg.solve_continuous_lyapunov(a, np.outer(delta_end, delta_end) - np.outer(delta, delta))
        piece_first = x_forced * duration + transient_integral
        first += piece_first
        second += (
            np.outer(x_forced, x_forced) * duration
            + np.outer(x_forced, transient_integral)
            + np.outer(transient_integral, x_forced)
            + w
        )
        supply_energy += voltage * piece_first[0]

        s = np.linspace(0.0, duration, samples_per_segment)
        step = scipy.linalg.expm(a * (s[1] - s[0]))
        sampled = np.empty((samples_per_segment, n))
        sampled[0] = delta
        for k in range(1, samples_per_segment):
            sampled[k] = step @ sampled[k - 1]
        times.append(t0 + s)
        states.append(sampled + x_forced)
        x_start = x_forced + delta_end
        t0 += duration

    mean = first / period
    mean_square = second / period
    motor_ms = mean_square[-1, -1]
    source_ms = mean_square[0, 0]
    capacitor_ms = mean_square[0, 0] - 2.0 * mean_square[0, -1] + mean_square[-1, -1] if lc_filter else 0.0
    state_samples = np.concatenate(states)
    motor_samples = state_samples[:, -1]
    return SteadyState(
        period=period,
        motor_current_mean=float(mean[-1]),
        motor_current_rms=float(math.sqrt(motor_ms)),
        motor_ripple_rms=float(math.sqrt(max(motor_ms - mean[-1] ** 2, 0.0))),
        motor_ripple_peak_to_peak=float(motor_samples.max() - motor_samples.min()),
        source_current_rms=float(math.sqrt(source_ms)),
        source_ripple_rms=float(math.sqrt(max(source_ms - mean[0] ** 2, 0.0))),
        motor_power=float(motor.resistance * motor_ms),
        bridge_power=float(source_resistance * source_ms),
        capacitor_power=float(lc_filter.capacitor_esr * capacitor_ms) if lc_filter else 0.0,
        supply_power=float(supply_energy / period),
        time=np.concatenate(times),
        motor_current=motor_samples,
        source_current=state_samples[:, 0],
    )


def drive_steady_state(
    modulation: Modulation,
    *,
    duty: float,
    supply_voltage: float,
    carrier_frequency: float = CARRIER_FREQUENCY_HZ,
    motor: MotorLoad = MotorLoad(),
    lc_filter: LCFilter | None = None,
    source_resistance: float = BRIDGE_RESISTANCE_OHM,
) -> SteadyState:
    """Steady state of a PWM bridge (§2.4) driving the motor, optionally through an LC filter."""
    segments = switching_segments(
        modulation, duty=duty, supply_voltage=supply_voltage, carrier_frequency=carrier_frequency
    )
    return periodic_steady_state(segments, motor=motor, lc_filter=lc_filter, source_resistance=source_resistance)


@dataclass(frozen=True)
class FilterCase:
    """One row of the ripple-current comparison (Table 2, 24.0 V, d = 0) with its measurements."""

    label: str
    lc_filter: LCFilter | None
    measured_ripple_rms: float
    measured_supply_current: float


THESIS_FILTER_CASES = (
    FilterCase("no filter", None, 1.030, 0.735),  # Table 2 (Fig. 17 text: 1.0 A RMS, 14.2 W)
    FilterCase("J. W. Miller 25 uH", LCFilter(MILLER_INDUCTANCE_H), 17e-3, 0.165),  # Table 2
    FilterCase("Panasonic 8R2 10 uH", LCFilter(PANASONIC_INDUCTANCE_H), 7.9e-3, 0.197),  # Table 2
    FilterCase("2 x Panasonic 8R2 20 uH", LCFilter(2 * PANASONIC_INDUCTANCE_H), 4.2e-3, 0.099),  # Table 2
)
"""Table 2 cases. Its caption says "0 % duty" and the text "50 % duty": the same point,
signed duty d = 0 being 50 % leg duty in locked anti-phase."""

FIGURE_17_MOTOR_POWER_W = 14.2
"""Mean motor power, SA60 directly on the motor at d = 0 (§2.4, Figure 17)."""
