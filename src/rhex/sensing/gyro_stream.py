"""A gyro read one sample at a time inside the 1 kHz loop, for controllers that use the gyro (§3.5).

The batch model of :mod:`rhex.sensing.gyro` filters whole recordings; a
controller needs each reading as it happens. This streaming reading keeps the
errors that matter within a hop: the power-up bias (drawn once, seeded),
white rate noise at the preset's angle random walk, the output latency as a
delay line (``GyroSpec.latency_s``: for the VG941-3D the 9 ms of §3.6's 11 ms
apparent delay that its update hold and filter do not explain), saturation of
the true rate at the input range and the output quantisation. The scale-factor
and nonlinearity errors, the bandwidth and update hold (the other 2 ms) and
bias wander are left to the batch model.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from rhex.sensing.gyro import GyroSpec


class StreamingGyro:
    """Three-axis body-rate readings (rad/s) at the control rate."""

    def __init__(self, spec: GyroSpec, period: float, rng: np.random.Generator):
        self.spec = spec
        self.rng = rng
        self.bias = rng.normal(0.0, spec.bias_turn_on_rad_s, 3)
        self.noise = spec.angle_random_walk_rad_s_per_sqrt_hz / np.sqrt(period)
        self.delay = deque([np.zeros(3)] * max(int(round(spec.latency_s / period)), 0))

    def read(self, true_rate: np.ndarray) -> np.ndarray:
        self.delay.append(np.clip(true_rate, -self.spec.input_range_rad_s, self.spec.input_range_rad_s))
        rate = self.delay.popleft() + self.bias + self.noise * self.rng.standard_normal(3)
        step = self.spec.quantisation_step_rad_s
        return np.round(rate / step) * step if step > 0 else rate
