"""The rotary stage of §3.6 (Fig. 33): a turntable with a slip ring, a quadrature encoder and rough manual speed control.

The gyro sits on the table with one of its axes on the spin axis; the slip
ring carries its power and data (no effect modelled). An operator turns a
speed knob through a series of levels from about -FS to +FS ("roughly -500
to 500 degree/s" for the ±500 °/s VG941-3D, §3.6): uneven steps, held for a
while, changed with smooth human ramps, and the speed wobbles a little in
proportion to itself. Time, the gyro's three outputs, the encoder angle and the
gyro's temperature are logged at 1000 samples/s (§3.6), and
:func:`calibrate_on_rotary_stage` fits §3.6's calibration to one sweep per
axis. Everything not in the thesis is marked "chosen".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from rhex.estimation.calibration import AxisResiduals, CalibrationSettings, fit_calibration
from rhex.estimation.calibration_file import GyroCalibration
from rhex.sensing.gyro import GyroUnit


@dataclass(frozen=True)
class StageSettings:
    """Stage, operator and logger; SI units and °C."""

    sample_rate_hz: float = 1000.0            # §3.6 "a rate of 1000 samples/s"
    encoder_counts_per_rev: int = 20000       # chosen: a 5000-line quadrature encoder read x4 ([40] not available)
    peak_fraction_of_range: float = 0.96      # chosen: the sweep's ends, as a fraction of the gyro's input range (§3.6 "roughly")
    speed_levels: int = 21                    # chosen: levels the operator visits from -peak to +peak
    level_scatter: float = 0.3                # chosen: levels miss even spacing by up to this fraction of a step
    hold_s: tuple[float, float] = (1.5, 3.0)  # chosen: time held at each level, uniform in this range
    ramp_s: tuple[float, float] = (0.3, 0.8)  # chosen: minimum-jerk ramp per level step, longer for larger changes
    wobble_fraction: float = 0.01             # chosen: std of the speed wobble, a fraction of the speed
    wobble_bandwidth_hz: float = 0.5          # chosen: the wobble is slow, as a hand on a knob
    rest_s: float = 1.0                       # chosen: stationary at the start and the end
    room_temperature_c: float = 23.0          # chosen; the thesis worked at a fixed room temperature (§3.3)
    self_heating_c: float = 2.0               # chosen: the 4.5 W VG941-3D (Table 4) warms its case
    heating_time_constant_s: float = 600.0    # chosen
    temperature_step_c: float = 0.0625        # chosen: resolution of the gyro's temperature sensor (§3.6 says it has one)


@dataclass(frozen=True, eq=False)
class RotaryStageLog:
    """One sweep's log (§3.6), one row per sample; ``true_stage_rate_rad_s`` is simulation truth, not logged on the real stage."""

    stage_axis: int                                  # gyro axis on the spin axis: 0 x, 1 y, 2 z
    time_s: NDArray[np.float64] = field(repr=False)
    gyro_rate_rad_s: NDArray[np.float64] = field(repr=False)   # (N, 3), the gyro's raw outputs
    encoder_angle_rad: NDArray[np.float64] = field(repr=False)  # whole encoder counts
    temperature_c: NDArray[np.float64] = field(repr=False)
    true_stage_rate_rad_s: NDArray[np.float64] = field(repr=False)


def manual_speed_profile(
    *, peak_rate_rad_s: float, rng: np.random.Generator, settings: StageSettings = StageSettings()
) -> NDArray[np.float64]:
    """Stage rate (rad/s) at each sample of one sweep: rest, levels from -peak up to +peak, back to rest."""
    step = 2.0 * peak_rate_rad_s / (settings.speed_levels - 1)
    levels = np.linspace(-peak_rate_rad_s, peak_rate_rad_s, settings.speed_levels)
    levels[1:-1] += rng.uniform(-settings.level_scatter, settings.level_scatter, settings.speed_levels - 2) * step
    targets = np.concatenate([[0.0], levels, [0.0]])
    dt = 1.0 / settings.sample_rate_hz
    pieces = [np.zeros(round(settings.rest_s / dt))]
    for previous, target in zip(targets[:-1], targets[1:]):
        ramp_s = rng.uniform(*settings.ramp_s) * max(1.0, abs(target - previous) / step)
        phase = np.arange(1, round(ramp_s / dt) + 1) / round(ramp_s / dt)
        pieces.append(previous + (target - previous) * phase**3 * (10.0 - 15.0 * phase + 6.0 * phase**2))
        hold_s = settings.rest_s if target == 0.0 else rng.uniform(*settings.hold_s)
        pieces.append(np.full(round(hold_s / dt), target))
    command = np.concatenate(pieces)
    b, a = signal.butter(2, settings.wobble_bandwidth_hz, fs=settings.sample_rate_hz)
    wobble = signal.lfilter(b, a, rng.standard_normal(command.size))
    wobble *= settings.wobble_fraction / np.std(wobble)
    return command * (1.0 + wobble)


def run_rotary_stage(
    unit: GyroUnit, *, stage_axis: int, rng: np.random.Generator, settings: StageSettings = StageSettings()
) -> RotaryStageLog:
    """Mount ``unit`` with axis ``stage_axis`` on the spin axis, sweep the speed once, and log as §3.6 did."""
    if stage_axis not in (0, 1, 2):
        raise ValueError(f"stage axis must be 0, 1 or 2, got {stage_axis}")
    rate = manual_speed_profile(
        peak_rate_rad_s=settings.peak_fraction_of_range * unit.spec.input_range_rad_s, rng=rng, settings=settings
    )
    dt = 1.0 / settings.sample_rate_hz
    time = np.arange(rate.size) * dt
    angle = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * dt)])
    count_angle = 2.0 * math.pi / settings.encoder_counts_per_rev
    encoder_angle = np.floor(angle / count_angle) * count_angle
    body_rate = np.zeros((rate.size, 3))
    body_rate[:, stage_axis] = rate
    gyro_rate = unit.measure(body_rate, sample_rate_hz=settings.sample_rate_hz, rng=rng)
    warm = settings.room_temperature_c + settings.self_heating_c * (1.0 - np.exp(-time / settings.heating_time_constant_s))
    temperature = np.round(warm / settings.temperature_step_c) * settings.temperature_step_c
    return RotaryStageLog(
        stage_axis=stage_axis,
        time_s=time,
        gyro_rate_rad_s=gyro_rate,
        encoder_angle_rad=encoder_angle,
        temperature_c=temperature,
        true_stage_rate_rad_s=rate,
    )


def calibrate_on_rotary_stage(
    unit: GyroUnit,
    *,
    rng: np.random.Generator,
    stage: StageSettings = StageSettings(),
    settings: CalibrationSettings = CalibrationSettings(),
) -> tuple[GyroCalibration, tuple[AxisResiduals, AxisResiduals, AxisResiduals]]:
    """Sweep ``unit`` on the stage once per axis (x, y, z) and fit each (§3.6); seeded by ``rng``."""
    sweeps = [run_rotary_stage(unit, stage_axis=axis, rng=rng, settings=stage) for axis in range(3)]
    return fit_calibration(
        sweeps,
        gyro=unit.spec.slug,
        unit_seed=unit.unit_seed,
        decoupling_matrix=unit.decoupling_matrix,
        full_scale_rad_s=unit.spec.input_range_rad_s,
        settings=settings,
    )
