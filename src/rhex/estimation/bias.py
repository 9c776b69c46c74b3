"""Gyro bias from the robot standing still, as §3.3 did for the ENC-03J: average the gyro over a still second.

§3.3: "The average output of the gyro for a one second period at the beginning
of the experiment is used to estimate the bias rate for the integration."
Here the still period is found, not assumed: the accelerometer is cut into
short blocks, and a block is still when each axis varies less than a
threshold and its mean magnitude is g. The first run of still blocks within
the record's first ``search_s`` is the rest; its last second there (the
robot has settled on its springs by then) is averaged. The standard error comes from batch means, since held and
band-limited gyro outputs are correlated from sample to sample.

A robot spinning at a constant rate about the vertical would pass as still
(its accelerometer reads a constant g): the test cannot see that, and a
standing robot does not do it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class RestSettings:
    """The stillness test and the averaging, SI units."""

    block_s: float = 0.1                  # chosen: the stillness test's block, several gyro update periods long
    max_accel_std_m_s2: float = 0.1       # chosen: 10 mg, five times the accelerometer presets' 2.1 mg noise; a gait is ~1 g
    max_gravity_error: float = 0.02       # chosen: a still block's mean |a| is within 2 % of g
    window_s: float = 1.0                 # §3.3 "a one second period at the beginning"
    search_s: float = 2.0                 # chosen: "at the beginning": the rest lies in the record's first 2 s
    min_window_s: float = 0.5             # chosen: refuse to estimate from less than this
    batches: int = 10                     # chosen: batch means for the standard error


@dataclass(frozen=True, eq=False)
class RestBias:
    """The bias averaged over samples [start, stop) and what else the rest tells (body axes, SI)."""

    bias_rad_s: NDArray[np.float64] = field(repr=False)             # (3,)
    standard_error_rad_s: NDArray[np.float64] = field(repr=False)   # (3,), from batch means
    start: int
    stop: int


def still_blocks(
    specific_force_m_s2: ArrayLike, *, sample_rate_hz: float, gravity_m_s2: float, settings: RestSettings = RestSettings()
) -> NDArray[np.bool_]:
    """One flag per whole block of the record: the accelerometer says the robot was still."""
    force = np.asarray(specific_force_m_s2, dtype=float)
    size = max(1, round(settings.block_s * sample_rate_hz))
    blocks = force[: force.shape[0] // size * size].reshape(-1, size, 3)
    quiet = np.all(blocks.std(axis=1) < settings.max_accel_std_m_s2, axis=1)
    level = np.abs(np.linalg.norm(blocks.mean(axis=1), axis=1) - gravity_m_s2) < settings.max_gravity_error * gravity_m_s2
    return quiet & level


def rest_bias(
    gyro_rate_rad_s: ArrayLike,
    specific_force_m_s2: ArrayLike,
    *,
    sample_rate_hz: float,
    gravity_m_s2: float,
    settings: RestSettings = RestSettings(),
) -> RestBias:
    """Average the gyro (N x 3, rad/s) over the last ``window_s`` of the first still run in the first ``search_s`` (§3.3).

    Raises ValueError when that part of the record has no still run of at least ``min_window_s``.
    """
    rates = np.asarray(gyro_rate_rad_s, dtype=float)
    force = np.asarray(specific_force_m_s2, dtype=float)
    if rates.shape != force.shape or rates.ndim != 2 or rates.shape[1] != 3:
        raise ValueError(f"gyro rates and specific force must both be (N, 3), got {rates.shape} and {force.shape}")
    size = max(1, round(settings.block_s * sample_rate_hz))
    searched = force[: round(settings.search_s * sample_rate_hz)]
    still = still_blocks(searched, sample_rate_hz=sample_rate_hz, gravity_m_s2=gravity_m_s2, settings=settings)
    first = int(np.argmax(still)) if still.any() else still.size
    end = first
    while end < still.size and still[end]:
        end += 1
    stop = end * size
    start = max(first * size, stop - round(settings.window_s * sample_rate_hz))
    if stop - start < settings.min_window_s * sample_rate_hz:
        raise ValueError(f"the robot is not still for {settings.min_window_s:g} s in the first {settings.search_s:g} s "
                         f"(the accelerometer varies more than {settings.max_accel_std_m_s2:g} m/s^2 or its mean is not g)")
    window = rates[start:stop]
    batch = window.shape[0] // settings.batches
    means = window[: batch * settings.batches].reshape(settings.batches, batch, 3).mean(axis=1)
    return RestBias(
        bias_rad_s=window.mean(axis=0),
        standard_error_rad_s=means.std(axis=0, ddof=1) / math.sqrt(settings.batches),
        start=start,
        stop=stop,
    )
