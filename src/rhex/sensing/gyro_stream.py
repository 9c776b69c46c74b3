"""Gyros read one sample at a time inside the 1 kHz loop, for controllers that use the gyro (§3.5).

The batch model of :mod:`rhex.sensing.gyro` filters whole recordings; a
controller needs each reading as it happens. :class:`StreamingGyros` is that
model run causally, one host sample per :meth:`~StreamingGyros.read`, with the
same steps in the same order and the same arithmetic: the unit's axis
misalignment and the bandwidth (the same discrete Butterworth, its state
advanced one sample at a time), then the gyro's own sampling at its update
rate and clock phase, its output latency and the hold until the host reads it
(for the VG941-3D, 9 ms latency + 1.8 ms mean hold + 0.2 ms filter delay: the
11 ms apparent delay of §3.6), then at each gyro sample the scale-factor error
and nonlinearity, the bias (turn-on and Gauss-Markov wander) and white noise at
the preset's angle random walk, and last the saturation of that *reported* rate
at the input range and its quantisation (as :meth:`GyroUnit.report`). The random
terms are drawn in the batch model's order (:class:`rhex.sensing.gyro.GyroPowerUp`),
so a recording read sample by sample gives the batch model's output for the same
generator state (tested to 1e-12: the misalignment's sums are rounded in another
order than the batch model's matrix product, so they may differ in the last bit).

One :class:`StreamingGyros` reads the gyros of a batch of robots at once, compiled:
robot r carries its own unit and its own power-up, drawn from its own generator.
Each sensing axis's rate is the misalignment row's sum fma(w_z, M_j2, fma(w_x, M_j0,
w_y M_j1)) in that order, each fused multiply-add rounded once: one fixed
arithmetic, the same on every machine, and the order numpy's product of a rate and
a matrix takes with OpenBLAS's dgemv on an AVX2 machine, with which the README's figures
were measured when each robot's gyro was read in Python: they stand to the bit.

Given a spec only, the unit fitted is unit number ``ROBOT_UNIT_SEED`` of it: the
robot carries one gyro. The readings are the raw sensing-axis rates, as the
gyro reports them: the decoupling matrix and the nonlinearity polynomial of the
§3.5 interface (:class:`rhex.estimation.gyro_interface.GyroInterface`) are not
applied. Left out, as in the batch model: temperature effects.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import llvmlite.ir as llvm_ir
import numpy as np
from numba import njit, types
from numba.extending import intrinsic
from numpy.typing import NDArray

from rhex.sensing.gyro import DRAWS_PER_SAMPLE, GyroPowerUp, GyroSpec, GyroUnit, bandwidth_filter

ROBOT_UNIT_SEED = 0   # the unit fitted when only a spec is given (the attitude trials' default unit, too)
DRAW_BLOCK = 1000     # gyro samples whose standard normals are drawn from the generator at once


def gyro_generator(seed: int) -> np.random.Generator:
    """A run's gyro noise generator: the first child of its ``seed``'s stream (``SeedSequence.spawn``), apart from
    the seed's own, which the bus voltmeter draws. Neither stream depends on how many draws the other made, so a
    run's readings do not depend on its length: a shorter run's are the first of a longer one's."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


class StreamingGyros:
    """The gyros of R robots read at the control rate: each :meth:`read` is one host sample of
    :meth:`GyroUnit.measure` for each robot read (module docstring)."""

    def __init__(self, gyros: Sequence[GyroSpec | GyroUnit], period: float):
        """``gyros``: robot r's unit, or a spec (then its unit number ``ROBOT_UNIT_SEED``); ``period``: the
        host's sample period (s). A robot's gyro is read only after its :meth:`power_up`."""
        units = [g if isinstance(g, GyroUnit) else GyroUnit.draw(g, unit_seed=ROBOT_UNIT_SEED) for g in gyros]
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be > 0 s, got {period}")
        for unit in units:
            if not unit.spec.latency_s >= 0:
                raise ValueError(f"a gyro read as it runs needs latency_s >= 0, got {unit.spec.latency_s}")
        n = len(units)
        self.units = units
        self.sample_rate_hz = 1.0 / period          # the batch model's host rate, so its instants k / rate
        terms = [len(u.spec.nonlinearity_coefficients) for u in units]
        # Band-limited rates of the latest host samples: a new gyro sample's instant lies after the
        # previous host sample's minus the latency, so this many back always reach it.
        depth = [math.ceil(u.spec.latency_s * self.sample_rate_hz) + 3 for u in units]
        self._misalignment = np.array([u.misalignment_matrix for u in units]).reshape(n, 3, 3)
        self._unit = np.zeros((n, _COEFFICIENTS + max(terms, default=1)))  # per robot: its unit's (columns below)
        for r, u in enumerate(units):
            num, den, steady = bandwidth_filter(u.spec.bandwidth_hz, self.sample_rate_hz)  # 2nd order, den[0] = 1
            self._unit[r, :_COEFFICIENTS] = (*num, *den[1:], *steady, *(1.0 + u.scale_factor_errors),
                                             u.full_scale_rad_s, u.spec.quantisation_step_rad_s)
            self._unit[r, _COEFFICIENTS:_COEFFICIENTS + terms[r]] = u.spec.nonlinearity_coefficients
        self._power = np.zeros((n, 9))               # per robot: its power-up's (below)
        self._count = np.zeros((n, 6), dtype=np.int64)                          # per robot: the stream's counts (below)
        self._count[:, _DEPTH], self._count[:, _TERMS] = depth, terms
        self._state = np.zeros((n, 12))              # per robot: its state (below)
        self._history = np.zeros((n, max(depth, default=1), 3))
        self._draws = np.zeros((n, DRAW_BLOCK, DRAWS_PER_SAMPLE))
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._all = np.arange(n)
        self.powered = np.zeros(n, dtype=np.bool_)
        self.readings = np.zeros((n, 3))            # rad/s, sensing axes: each robot's latest reading

    def power_up(self, r: int, rng: np.random.Generator) -> None:
        """Robot ``r``'s gyro from power-up: ``rng`` draws it (:class:`rhex.sensing.gyro.GyroPowerUp`) at once,
        then the per-sample normals ``DRAW_BLOCK`` samples at a time, when they are needed."""
        power = GyroPowerUp.draw(self.units[r].spec, self.sample_rate_hz, rng)
        clock = power.clock
        self._rngs[r] = rng
        self._power[r] = (clock.latency_s, clock.update_rate_hz or 0.0, clock.phase_s, power.noise_std,
                          power.wander_decay, power.wander_drive_std, *power.turn_on_bias)
        first = clock.newest(0)                      # the gyro sample host sample 0 reads
        self._count[r, _K:] = (0, first, first, DRAW_BLOCK)
        self._state[r] = 0.0
        self._state[r, _WANDER:] = power.initial_wander
        self._history[r] = self.readings[r] = 0.0
        self.powered[r] = True

    def read(self, true_rates: NDArray[np.float64], ids: NDArray[np.int64] | None = None) -> NDArray[np.float64]:
        """The readings (R, 3, rad/s, sensing axes) at this host sample of the robots ``ids`` (None: all), for their
        true body rates (R, 3, rad/s; the rows ``ids`` read) at its instant: ``readings``, whose rows ``ids`` are
        updated (the others are as they were). The array is the gyros' own: copy it to keep or change it."""
        ids = self._all if ids is None else ids
        if not self.powered[ids].all():
            raise ValueError(f"robot {int(ids[~self.powered[ids]][0])}'s gyro is read before its power-up")
        at = _read(True, 0, ids, self.sample_rate_hz, true_rates, self._misalignment, self._unit, self._power,
                   self._count, self._state, self._history, self._draws, self.readings)
        while at >= 0:         # a robot out of draws: its next block from its generator, then on from it
            r = ids[at]
            self._draws[r] = self._rngs[r].standard_normal((DRAW_BLOCK, DRAWS_PER_SAMPLE))
            self._count[r, _ROW] = 0
            at = _read(False, at, ids, self.sample_rate_hz, true_rates, self._misalignment, self._unit,
                       self._power, self._count, self._state, self._history, self._draws, self.readings)
        return self.readings


# The per-robot rows' columns. A unit's: the filter (b0 b1 b2 a1 a2, its steady state per unit input s0 s1), the
# gain per axis (1 + scale-factor error), the full scale and the quantisation step, then the nonlinearity's
# coefficients (lowest order first). A power-up's: the clock (latency, update rate (0: analog), phase), the white
# noise's std, the wander's decay and drive std, the turn-on bias per axis. The stream's counts: the history's
# depth, the coefficients' count, host samples read, the first gyro sample, the next to take, the draws' next row.
# Its state: the filter's two delays per axis (transposed direct form II), host sample 0's band-limited rate, the
# wander per axis.
_GAIN, _TOP, _STEP, _COEFFICIENTS = 7, 10, 11, 12
_LATENCY, _UPDATE, _PHASE, _NOISE, _DECAY, _DRIVE, _TURN_ON = range(7)
_DEPTH, _TERMS, _K, _FIRST, _NEXT, _ROW = range(6)
_FIRST_RATE, _WANDER = 6, 9


@intrinsic
def _fma(typingctx, a, b, c):
    """a b + c rounded once (LLVM's fma)."""
    def codegen(context, builder, signature, args):
        double = llvm_ir.DoubleType()
        fma = builder.module.declare_intrinsic("llvm.fma", [double], llvm_ir.FunctionType(double, [double] * 3))
        return builder.call(fma, args)
    return types.float64(types.float64, types.float64, types.float64), codegen


@njit(cache=True, nogil=True)
def _read(filter_first, at, ids, rate, true_rates, misalignment, unit, power, count, state, history, draws,
          readings):  # pragma: no cover - compiled
    """One host sample of the robots ``ids``: with ``filter_first``, steps 1-2 for each (the sensed rate,
    band-limited as scipy.signal.lfilter's recursion, its state at the first sample the steady state for that
    sample, into the history); then from ``ids[at]`` on steps 3-5, every gyro sample the host sample now reads,
    taken (its rate interpolated between host samples as ``numpy.interp`` does, then :meth:`GyroUnit.report`'s
    errors) and held. Returns the index into ``ids`` of a robot that needs its next block of draws (-1: none)."""
    if filter_first:
        for r in ids:
            w, m, f, z, k = true_rates[r], misalignment[r], unit[r], state[r], count[r, _K]
            for j in range(3):
                x = _fma(w[2], m[j, 2], _fma(w[0], m[j, 0], w[1] * m[j, 1]))
                if k == 0:
                    z[2 * j], z[2 * j + 1] = f[5] * x, f[6] * x
                y = z[2 * j] + f[0] * x
                z[2 * j], z[2 * j + 1] = z[2 * j + 1] + x * f[1] - y * f[3], x * f[2] - y * f[4]
                history[r, k % count[r, _DEPTH], j] = y
                if k == 0:
                    z[_FIRST_RATE + j] = y
    for p in range(at, len(ids)):
        r = ids[p]
        c, u, z, depth, k = power[r], unit[r], state[r], count[r, _DEPTH], count[r, _K]
        digital = c[_UPDATE] != 0.0
        newest = math.floor((k / rate - c[_LATENCY] - c[_PHASE]) * c[_UPDATE]) if digital else k
        while count[r, _NEXT] <= newest:
            if count[r, _ROW] == draws.shape[1]:
                return p
            n = count[r, _NEXT]
            s = c[_PHASE] + n / c[_UPDATE] if digital else n / rate - c[_LATENCY]
            j = math.floor(s * rate)
            while j > 0 and j / rate > s:
                j -= 1
            while (j + 1) / rate <= s:
                j += 1
            d = draws[r, count[r, _ROW]]
            count[r, _ROW] += 1
            for i in range(3):
                if s <= 0.0:
                    value = z[_FIRST_RATE + i]
                elif j >= k or j / rate == s:
                    value = history[r, min(j, k) % depth, i]
                else:
                    t0, t1 = j / rate, (j + 1) / rate
                    v0, v1 = history[r, j % depth, i], history[r, (j + 1) % depth, i]
                    value = (v1 - v0) / (t1 - t0) * (s - t0) + v0
                if n != count[r, _FIRST]:
                    z[_WANDER + i] = z[_WANDER + i] * c[_DECAY] + d[i] * c[_DRIVE]
                terms = count[r, _TERMS]
                series = u[_COEFFICIENTS + terms - 1] + 0.0 * value          # power_series: Horner's rule
                for q in range(terms - 2, -1, -1):
                    series = u[_COEFFICIENTS + q] + series * value
                reported = (value * u[_GAIN + i] + series + (c[_TURN_ON + i] + z[_WANDER + i])
                            + d[3 + i] * c[_NOISE])
                reported = min(max(reported, -u[_TOP]), u[_TOP])
                if u[_STEP] > 0.0 and math.isfinite(reported / u[_STEP]):
                    reported = np.rint(reported / u[_STEP]) * u[_STEP]
                readings[r, i] = reported
            count[r, _NEXT] = n + 1
        count[r, _K] = k + 1
    return -1
