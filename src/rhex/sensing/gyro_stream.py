"""A gyro read one sample at a time inside the 1 kHz loop, for controllers that use the gyro (§3.5).

The batch model of :mod:`rhex.sensing.gyro` filters whole recordings; a
controller needs each reading as it happens. :class:`StreamingGyro` is that
model run causally, one host sample per :meth:`~StreamingGyro.read`, with the
same steps in the same order and the same arithmetic: the unit's axis
misalignment and the bandwidth (the same discrete Butterworth, its state
advanced one sample at a time), then the gyro's own sampling at its update
rate and clock phase, its output latency and the hold until the host reads it
(for the VG941-3D, 9 ms latency + 1.8 ms mean hold + 0.2 ms filter delay: the
11 ms apparent delay of §3.6), then at each gyro sample the scale-factor error
and nonlinearity, the bias (turn-on and Gauss-Markov wander) and white noise at
the preset's angle random walk, and last the saturation of that *reported* rate
at the input range and its quantisation (:meth:`GyroUnit.report`, shared with
the batch model). The random terms are drawn in the batch model's order
(:class:`rhex.sensing.gyro.GyroPowerUp`), so a recording read sample by sample
gives the batch model's output for the same generator state (tested).

Given a spec only, the unit fitted is unit number ``ROBOT_UNIT_SEED`` of it: the
robot carries one gyro. The readings are the raw sensing-axis rates, as the
gyro reports them: the decoupling matrix and the nonlinearity polynomial of the
§3.5 interface (:class:`rhex.estimation.gyro_interface.GyroInterface`) are not
applied. Left out, as in the batch model: temperature effects.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rhex.sensing.gyro import DRAWS_PER_SAMPLE, GyroPowerUp, GyroSpec, GyroUnit, bandwidth_filter

ROBOT_UNIT_SEED = 0   # the unit fitted when only a spec is given (the attitude trials' default unit, too)
DRAW_BLOCK = 1000     # gyro samples whose standard normals are drawn from the generator at once


class StreamingGyro:
    """One gyro unit read at the control rate: each :meth:`read` is one host sample of
    :meth:`GyroUnit.measure` (module docstring)."""

    def __init__(self, gyro: GyroSpec | GyroUnit, period: float, rng: np.random.Generator):
        """``gyro``: the unit, or a spec (then its unit number ``ROBOT_UNIT_SEED``); ``period``: the host's
        sample period (s); ``rng`` draws this power-up (:class:`rhex.sensing.gyro.GyroPowerUp`) at once,
        then the per-sample normals ``DRAW_BLOCK`` samples at a time."""
        unit = gyro if isinstance(gyro, GyroUnit) else GyroUnit.draw(gyro, unit_seed=ROBOT_UNIT_SEED)
        spec = unit.spec
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        if not spec.latency_s >= 0:
            raise ValueError(f"a gyro read as it runs needs latency_s >= 0, got {spec.latency_s}")
        self.unit, self.spec, self.rng = unit, spec, rng
        self.sample_rate_hz = 1.0 / period          # the batch model's host rate, so its instants k / rate
        num, den, steady = bandwidth_filter(spec.bandwidth_hz, self.sample_rate_hz)   # 2nd order, den[0] = 1
        self._filter = (*num.tolist(), *den[1:].tolist())
        self._steady = steady.tolist()
        self._state = [0.0] * 6                     # the filter's two delays per axis (transposed direct form II)
        self.power_up = GyroPowerUp.draw(spec, self.sample_rate_hz, rng)
        clock = self.power_up.clock
        # Band-limited rates of the latest host samples: a new gyro sample's instant lies after the
        # previous host sample's minus the latency, so this many back always reach it.
        self._depth = math.ceil(spec.latency_s * self.sample_rate_hz) + 3
        self._history: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * self._depth
        self._first = (0.0, 0.0, 0.0)               # host sample 0's: the rate before the log began
        self._k = 0                                 # host samples read
        self._first_sample = clock.newest(0)        # the gyro sample host sample 0 reads
        self._next = self._first_sample             # the next gyro sample to take
        self._turn_on = self.power_up.turn_on_bias.tolist()
        self._wander = self.power_up.initial_wander.tolist()
        self._draws: list[list[float]] = []
        self._row = 0
        self._held: NDArray[np.float64] = np.zeros(3)

    def read(self, true_rate: NDArray[np.float64]) -> NDArray[np.float64]:
        """The reading (3, rad/s, sensing axes) at this host sample, for the true body rate (3, rad/s) at
        its instant. The array is read-only and shared by the readings that hold the same gyro sample."""
        k = self._k
        x0, x1, x2 = self.unit.sense(true_rate).tolist()
        if k == 0:
            s0, s1 = self._steady
            self._state = [s0 * x0, s1 * x0, s0 * x1, s1 * x1, s0 * x2, s1 * x2]
        b0, b1, b2, a1, a2 = self._filter
        z = self._state
        # scipy.signal.lfilter's recursion, one sample per axis: y = z0 + b0 x; z0 = z1 + b1 x - a1 y; z1 = b2 x - a2 y
        y0 = z[0] + b0 * x0
        y1 = z[2] + b0 * x1
        y2 = z[4] + b0 * x2
        z[0], z[1] = z[1] + x0 * b1 - y0 * a1, x0 * b2 - y0 * a2
        z[2], z[3] = z[3] + x1 * b1 - y1 * a1, x1 * b2 - y1 * a2
        z[4], z[5] = z[5] + x2 * b1 - y2 * a1, x2 * b2 - y2 * a2
        sample = (y0, y1, y2)
        self._history[k % self._depth] = sample
        if k == 0:
            self._first = sample
        newest = self.power_up.clock.newest(k)
        while self._next <= newest:
            self._held = self._take(self._next, k)
            self._next += 1
        self._k = k + 1
        return self._held

    def _take(self, n: int, k: int) -> NDArray[np.float64]:
        """Gyro sample ``n``, taken while host sample ``k`` is the latest: its rate interpolated
        between host samples as ``numpy.interp`` does, then the errors of :meth:`GyroUnit.report`."""
        power = self.power_up
        s = power.clock.time(n)
        rate = self.sample_rate_hz
        j = math.floor(s * rate)
        while j > 0 and j / rate > s:
            j -= 1
        while (j + 1) / rate <= s:
            j += 1
        if s <= 0.0:
            value = self._first
        elif j >= k or j / rate == s:
            value = self._history[min(j, k) % self._depth]
        else:
            t0, t1 = j / rate, (j + 1) / rate
            y0, y1 = self._history[j % self._depth], self._history[(j + 1) % self._depth]
            value = tuple((v1 - v0) / (t1 - t0) * (s - t0) + v0 for v0, v1 in zip(y0, y1))
        if self._row == len(self._draws):
            self._draws = self.rng.standard_normal((DRAW_BLOCK, DRAWS_PER_SAMPLE)).tolist()
            self._row = 0
        d = self._draws[self._row]
        self._row += 1
        if n != self._first_sample:
            decay, drive = power.wander_decay, power.wander_drive_std
            self._wander = [w * decay + e * drive for w, e in zip(self._wander, d[:3])]
        report, noise = self.unit.report, power.noise_std
        reported = np.array([report(value[i], self._turn_on[i] + self._wander[i], d[3 + i] * noise, i) for i in range(3)])
        reported.setflags(write=False)
        return reported
