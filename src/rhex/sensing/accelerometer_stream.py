"""Accelerometers read one sample at a time inside the 1 kHz loop, for controllers that fuse gravity (§3.8).

:meth:`rhex.sensing.accelerometer.AccelerometerUnit.measure` run causally, one host sample per
:meth:`StreamingAccelerometers.read`, with the same steps in the same order: the unit's axis misalignment and
scale-factor errors, the power-up's turn-on bias and white noise, saturation at the range, the output
Butterworth (the same discrete filter, its state advanced one sample at a time, in steady state on the first
sample) and the host ADC's quantisation. The random terms are drawn in the batch model's order (the bias, then
three standard normals a sample), so a recording read sample by sample gives the batch model's output for the
same generator state (tested to 1e-12: the misalignment's sums are rounded in another order than the batch
model's matrix product).

One :class:`StreamingAccelerometers` reads the accelerometers of a batch of robots at once, compiled: robot r
carries its own unit and power-up, drawn from its own generator (:func:`accelerometer_generator`). Given a spec
only, the unit fitted is unit number ``ROBOT_UNIT_SEED`` of it, as the gyro's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

from rhex.sensing.accelerometer import AccelerometerSpec, AccelerometerUnit
from rhex.sensing.gyro import bandwidth_filter
from rhex.sensing.gyro_stream import DRAW_BLOCK, ROBOT_UNIT_SEED


def accelerometer_generator(seed: int) -> np.random.Generator:
    """A run's accelerometer noise generator: the second child of its ``seed``'s stream (``SeedSequence.spawn``;
    the gyro draws from the first, :func:`rhex.sensing.gyro_stream.gyro_generator`, the bus voltmeter from the
    seed's own), so that no sensor's readings depend on how many draws another made."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])


class StreamingAccelerometers:
    """The accelerometers of R robots read at the control rate: each :meth:`read` is one host sample of
    :meth:`AccelerometerUnit.measure` for each robot read (module docstring)."""

    def __init__(self, accelerometers: Sequence[AccelerometerSpec | AccelerometerUnit], period: float):
        """``accelerometers``: robot r's unit, or a spec (then its unit number ``ROBOT_UNIT_SEED``); ``period``:
        the host's sample period (s). A robot's accelerometer is read only after its :meth:`power_up`."""
        units = [a if isinstance(a, AccelerometerUnit) else AccelerometerUnit.draw(a, unit_seed=ROBOT_UNIT_SEED)
                 for a in accelerometers]
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        n, rate = len(units), 1.0 / period
        self.units = units
        # per robot: the misalignment (rows: sensing axes), then its columns: the gain per axis, the filter
        # (b0 b1 b2 a1 a2, its unit steady state s0 s1), the white noise's std, the range and the quantisation step
        self._misalignment = np.array([u.misalignment_matrix for u in units]).reshape(n, 3, 3)
        self._unit = np.zeros((n, 13))
        for r, u in enumerate(units):
            num, den, steady = bandwidth_filter(u.spec.bandwidth_hz, rate)
            self._unit[r] = (*(1.0 + u.scale_factor_errors), *num, *den[1:], *steady,
                             u.spec.noise_density_m_s2_per_sqrt_hz * math.sqrt(0.5 * rate), u.spec.range_m_s2,
                             u.spec.quantisation_step_m_s2)
        self._bias = np.zeros((n, 3))
        self._state = np.zeros((n, 6))               # per robot: the filter's two delays per axis
        self._count = np.zeros((n, 2), dtype=np.int64)   # per robot: host samples read, the draws' next row
        self._draws = np.zeros((n, DRAW_BLOCK, 3))
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._all = np.arange(n)
        self.powered = np.zeros(n, dtype=np.bool_)
        self.readings = np.zeros((n, 3))            # m/s^2, sensing axes: each robot's latest reading

    def power_up(self, r: int, rng: np.random.Generator) -> None:
        """Robot ``r``'s accelerometer from power-up: ``rng`` draws its turn-on bias at once, then the per-sample
        normals ``DRAW_BLOCK`` samples at a time, when they are needed."""
        self._rngs[r] = rng
        self._bias[r] = rng.normal(0.0, self.units[r].spec.bias_turn_on_m_s2, 3)
        self._count[r] = (0, DRAW_BLOCK)
        self._state[r] = self.readings[r] = 0.0
        self.powered[r] = True

    def read(self, specific_force: NDArray[np.float64], ids: NDArray[np.int64] | None = None) -> NDArray[np.float64]:
        """The readings (R, 3, m/s^2, sensing axes) at this host sample of the robots ``ids`` (None: all), for their
        true specific forces (R, 3, m/s^2, body axes, gravity included: +g up at rest; the rows ``ids`` read):
        ``readings``, whose rows ``ids`` are updated. The array is the accelerometers' own: copy it to keep it."""
        ids = self._all if ids is None else ids
        if not self.powered[ids].all():
            raise ValueError(f"robot {int(ids[~self.powered[ids]][0])}'s accelerometer is read before its power-up")
        for r in ids[self._count[ids, 1] == DRAW_BLOCK]:      # out of draws: the next block from its generator
            self._draws[r] = self._rngs[r].standard_normal((DRAW_BLOCK, 3))
            self._count[r, 1] = 0
        _read(ids, specific_force, self._misalignment, self._unit, self._bias, self._state, self._count,
              self._draws, self.readings)
        return self.readings


@njit(cache=True, nogil=True)
def _read(ids, force, misalignment, unit, bias, state, count, draws, readings):  # pragma: no cover - compiled
    """One host sample of the robots ``ids`` (module docstring), into ``readings``."""
    for r in ids:
        f, m, u, z, k = force[r], misalignment[r], unit[r], state[r], count[r, 0]
        d = draws[r, count[r, 1]]
        for j in range(3):
            x = (f[0] * m[j, 0] + f[1] * m[j, 1] + f[2] * m[j, 2]) * u[j] + bias[r, j] + d[j] * u[10]
            x = min(max(x, -u[11]), u[11])
            if k == 0:                                       # the filter in steady state on the first sample
                z[2 * j], z[2 * j + 1] = u[8] * x, u[9] * x
            y = z[2 * j] + u[3] * x
            z[2 * j], z[2 * j + 1] = z[2 * j + 1] + x * u[4] - y * u[6], x * u[5] - y * u[7]
            readings[r, j] = np.rint(y / u[12]) * u[12] if u[12] > 0.0 else y
        count[r, 0] = k + 1
        count[r, 1] += 1
