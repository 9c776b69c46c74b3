"""Rate-gyro error models and the four gyros of Table 4 (thesis §3.3).

A :class:`GyroSpec` holds a data sheet (SI units); :meth:`GyroUnit.draw` makes
one manufactured three-axis unit of it (its axis misalignment and scale-factor
errors, fixed for that unit); :meth:`GyroUnit.measure` turns true body rates
(N x 3, rad/s, point samples at a fixed rate, e.g. a simulation's 1 kHz) into
what the unit reports at the same instants. The chain, in physical order:

1. axis non-orthogonality: each sensing axis is a unit vector near a body
   axis, rows of the misalignment matrix (the decoupling matrix of §3.5 is its inverse);
2. bandwidth: a 2nd-order Butterworth low-pass at the Table 4 bandwidth, which
   has -3 dB and -90° there, matching the ENV-05H's "7 to 10 Hz @ 90 deg phase
   shift" (§3.3); discretised exactly for an input linear between its samples;
3. the gyro's own sampling (update rate, Table 4) and output latency, then a
   hold until the host reads it; analog gyros (update "N/A") are sampled by
   the host ADC at the input rate;
4. scale-factor error and a nonlinear error polynomial in rate (Table 4
   "Nonlinearity", §3.6); bias, the sum of a turn-on value and a first-order
   Gauss-Markov wander; white rate noise of the angle random walk;
5. saturation of the reported rate at the input range and quantisation of it.

:class:`rhex.sensing.gyro_stream.StreamingGyros` runs this same chain one host
sample at a time (for controllers in the loop), compiled over a batch of robots: the
two share the filter coefficients (:func:`bandwidth_filter`), the clock
(:class:`GyroClock`), the order of the random draws (:class:`GyroPowerUp`) and the
arithmetic of steps 4-5 (:meth:`GyroUnit.report`), and give the same readings for the
same generator state (to rounding: the misalignment's sums are taken in another order).

The nonlinearity is error = -NL·FS·(0.8 u³ + 0.2 u²), u = rate/FS: its peak
over the range is Table 4's figure, it is compressive at both ends (like the
sine response of a Sagnac interferometer, §3.3) and has an even part, so the
degree-5 fit of §3.6 needs all its terms. Only the peak comes from the thesis.
The noise density N (rad/s/√Hz, the Table 4 "Angle Random Walk" in (°/h)/√Hz)
gives a per-sample standard deviation N·√f at a sample rate f, and an Allan
deviation N/√τ (τ in s), so σ(1 s) = 7.2 °/h for the VG941-3D, which is its
Table 4 resolution 0.002 °/s. Temperature effects (the "OTR" rows) are not
modelled: the thesis ran at a fixed temperature (§3.3, §3.7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rhex.errors import InputError

DEG = math.pi / 180.0          # rad per degree
DEG_PER_HOUR = DEG / 3600.0    # rad/s per °/h

NONLINEARITY_SHAPE = (0.0, 0.0, -0.2, -0.8)  # error / (NL·FS) in powers of u = rate / FS (module docstring)

# Host ADC that samples the analog gyros (chosen: the thesis does not describe RHex's analog inputs):
HOST_ADC_STEP_V = 5.0 / 2**16  # 16 bits over a 5 V span


def _analog_quantisation_step(scale_factor_mv_per_dps: float) -> float:
    """Rate step (rad/s) of one host ADC count for an analog gyro of this scale factor."""
    volts_per_rad_s = scale_factor_mv_per_dps * 1e-3 / DEG
    return HOST_ADC_STEP_V / volts_per_rad_s


@dataclass(frozen=True)
class GyroSpec:
    """Data sheet of a three-axis rate gyro, SI units; the presets cite Table 4 value by value."""

    slug: str
    name: str
    technology: str
    input_range_rad_s: float                 # saturation, ± this
    angle_random_walk_rad_s_per_sqrt_hz: float  # white rate-noise density N (= rad/√s)
    bias_turn_on_rad_s: float                # std of the bias drawn at each power-up
    bias_instability_rad_s: float            # stationary std of the Gauss-Markov bias wander
    bias_correlation_time_s: float           # its correlation time
    scale_factor_error_std: float            # std of each axis's scale-factor error (fraction)
    nonlinearity_of_full_scale: float        # peak nonlinear error / input range (fraction)
    misalignment_std_rad: float              # std of each sensing axis's tilt towards each other axis
    bandwidth_hz: float                      # -3 dB (and -90°) of the 2nd-order Butterworth
    update_rate_hz: float | None             # the gyro's own sample rate; None: analog, sampled by the host
    latency_s: float                         # from the gyro's sampling instant to its output
    quantisation_step_rad_s: float           # output resolution

    @property
    def nonlinearity_coefficients(self) -> NDArray[np.float64]:
        """Power-series coefficients c_j (rad/s per (rad/s)^j) of the nonlinear error in the sensed rate."""
        full_scale = self.input_range_rad_s
        peak = self.nonlinearity_of_full_scale * full_scale
        return np.array([peak * c / full_scale**j for j, c in enumerate(NONLINEARITY_SHAPE)])


ENC_03J = GyroSpec(
    slug="enc-03j",
    name="Murata ENC-03J",
    technology="Coriolis (vibrating prism)",
    input_range_rad_s=300.0 * DEG,            # Table 4; §3.3 "+/- 300 deg/s"
    angle_random_walk_rad_s_per_sqrt_hz=0.1 * DEG,  # chosen (N/S): taken equal to the ENV-05H's, same Murata technology (§3.3)
    bias_turn_on_rad_s=3.0 * DEG,             # chosen (N/S): §3.3 "the bias rate varies wildly between successive experiments"
    bias_instability_rad_s=0.3 * DEG,         # chosen (N/S): a tenth of the turn-on spread, as for the others
    bias_correlation_time_s=30.0,             # chosen (N/S): drift within one run, Fig. 28
    scale_factor_error_std=0.05,              # chosen (N/S)
    nonlinearity_of_full_scale=0.05,          # Table 4; §3.3 "Linearity is 5% of full-scale"
    misalignment_std_rad=1.0 * DEG,           # chosen (N/S): three single-axis parts on a bracket
    bandwidth_hz=50.0,                        # Table 4
    update_rate_hz=None,                      # Table 4 "N/A": analog output
    latency_s=0.0,                            # chosen: §3.6 reports a delay for the VG941-3D only
    # Table 4 scale factor 0.67 mV/(°/s); the text's 3 mV/(°/s) (§3.3) is not used: Table 4 is taken for every preset.
    quantisation_step_rad_s=_analog_quantisation_step(0.67),
)

ENV_05H = GyroSpec(
    slug="env-05h",
    name="Murata ENV-05H",
    technology="Coriolis (vibrating prism)",
    # Table 4 80 °/s; the text's ±60 °/s (§3.3) is not used: Table 4 is taken for every preset.
    input_range_rad_s=80.0 * DEG,
    angle_random_walk_rad_s_per_sqrt_hz=0.1 * DEG,  # N/S; Table 4 resolution 0.1 °/s read as N·√(1 Hz), as for the VG941-3D
    bias_turn_on_rad_s=0.5 * DEG,             # chosen (fixed temperature N/S): inside Table 4's 9 °/s over temperature; §3.3 "repeatable"
    bias_instability_rad_s=0.05 * DEG,        # chosen (N/S): a tenth of the turn-on spread
    bias_correlation_time_s=100.0,            # chosen (N/S)
    scale_factor_error_std=0.02,              # chosen (N/S)
    nonlinearity_of_full_scale=0.005,         # Table 4; §3.3 "0.5 % full-scale"
    misalignment_std_rad=1.0 * DEG,           # chosen (N/S): three single-axis parts on a bracket
    bandwidth_hz=7.0,                         # Table 4; §3.3 "7 and 10 Hz @ 90 deg phase shift", lower end
    update_rate_hz=None,                      # Table 4 "N/A": analog output
    latency_s=0.0,                            # chosen: §3.6 reports a delay for the VG941-3D only
    # Table 4 scale factor 22.2 mV/(°/s); the text's 25 mV/(°/s) (§3.3) is not used: Table 4 is taken for every preset.
    quantisation_step_rad_s=_analog_quantisation_step(22.2),
)

RD2100 = GyroSpec(
    slug="rd2100",
    name="KVH E-Core RD2100",
    technology="iFOG",
    input_range_rad_s=100.0 * DEG,            # Table 4
    angle_random_walk_rad_s_per_sqrt_hz=5.0 * DEG_PER_HOUR,  # Table 4, 5 (°/h)/√Hz
    bias_turn_on_rad_s=0.002 * DEG,           # Table 4 bias rate stability (fixed temperature)
    bias_instability_rad_s=0.0002 * DEG,      # chosen (N/S): a tenth of Table 4's bias stability
    bias_correlation_time_s=100.0,            # chosen (N/S)
    scale_factor_error_std=0.01,              # chosen (N/S)
    nonlinearity_of_full_scale=0.005,         # Table 4
    misalignment_std_rad=0.5 * DEG,           # chosen (N/S): single-axis units on a machined block
    bandwidth_hz=100.0,                       # Table 4
    update_rate_hz=100.0,                     # Table 4
    latency_s=0.0,                            # chosen: §3.6 reports a delay for the VG941-3D only
    quantisation_step_rad_s=_analog_quantisation_step(20.0),  # Table 4 scale factor 20 mV/(°/s), read by the host ADC
)

_VG941_UPDATE_HZ = 279.0  # Table 4
_VG941_BANDWIDTH_HZ = 1000.0  # Table 4
VG941_3D = GyroSpec(
    slug="vg941-3d",
    name="Fizoptika VG941-3D",
    technology="iFOG",
    input_range_rad_s=500.0 * DEG,            # Table 4; §3.3 "+/- 500 deg/s"
    angle_random_walk_rad_s_per_sqrt_hz=7.2 * DEG_PER_HOUR,  # Table 4, 7.2 (°/h)/√Hz
    bias_turn_on_rad_s=0.03 * DEG,            # Table 4; §3.3 "bias stability is < 0.03 deg/s at a fixed temperature"
    bias_instability_rad_s=0.003 * DEG,       # chosen (N/S): a tenth of that, so the ARW rules the Allan deviation at 1 s
    bias_correlation_time_s=100.0,            # chosen (N/S)
    scale_factor_error_std=0.01,              # chosen (N/S)
    nonlinearity_of_full_scale=0.10,          # Table 4, 10 % FS before calibration
    misalignment_std_rad=0.5 * DEG,           # chosen (N/S): §3.5 only says Fizoptika supplies a decoupling matrix
    bandwidth_hz=_VG941_BANDWIDTH_HZ,
    update_rate_hz=_VG941_UPDATE_HZ,
    # §3.6: the 11 ms apparent delay is this latency plus the mean hold (half an update period)
    # plus the Butterworth group delay at low frequency, √2 / (2π·bandwidth).
    latency_s=0.011 - 0.5 / _VG941_UPDATE_HZ - math.sqrt(2.0) / (2.0 * math.pi * _VG941_BANDWIDTH_HZ),
    quantisation_step_rad_s=2.0 * 500.0 * DEG / 2**22,  # §3.5 22-bit ADC, taken to span the ±500 °/s range
)

PRESETS: dict[str, GyroSpec] = {spec.slug: spec for spec in (ENC_03J, ENV_05H, RD2100, VG941_3D)}


def gyro_preset(slug: str) -> GyroSpec:
    """The Table 4 preset named ``slug`` (enc-03j, env-05h, rd2100, vg941-3d; case ignored)."""
    spec = PRESETS.get(slug.strip().lower())
    if spec is None:
        raise InputError(f"unknown gyro {slug!r}; allowed: {', '.join(PRESETS)}")
    return spec


def draw_axis_errors(unit_seed: int, misalignment_std_rad: float, scale_factor_error_std: float
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A three-axis sensor unit's fixed errors: unit sensing axes (rows, body coordinates) tilted by
    N(0, misalignment) towards each other axis, and each axis's scale-factor error N(0, std)."""
    rng = np.random.default_rng(unit_seed)
    tilts = rng.normal(0.0, misalignment_std_rad, (3, 3))
    axes = np.eye(3) + tilts * (1.0 - np.eye(3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return axes, rng.normal(0.0, scale_factor_error_std, 3)


def three_axis_samples(values: ArrayLike, sample_rate_hz: float, *, name: str, plural: bool) -> NDArray[np.float64]:
    """``values`` as a float (N x 3) array, N >= 1, all finite, sampled at a finite ``sample_rate_hz`` > 0;
    else a ValueError naming them ``name`` (``plural``: "contain", else "contains")."""
    samples = np.asarray(values, dtype=float)
    if samples.ndim != 2 or samples.shape[1] != 3 or samples.shape[0] == 0:
        raise ValueError(f"{name} must have shape (N, 3) with N >= 1, got {samples.shape}")
    if not np.all(np.isfinite(samples)):
        raise ValueError(f"{name} {'contain' if plural else 'contains'} NaN or infinite values")
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ValueError(f"sample rate must be > 0 Hz, got {sample_rate_hz}")
    return samples


@lru_cache(maxsize=64)
def bandwidth_filter(bandwidth_hz: float, sample_rate_hz: float
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The low-pass of :func:`band_limit` as ``scipy.signal.lfilter`` coefficients: numerator, denominator
    (leading 1) and the unit steady state (``lfilter_zi``: times a constant input, the state that holds it).
    Computed once per (bandwidth, rate), read-only; the streaming gyro advances the same filter one sample
    at a time."""
    from scipy import signal        # here, as in the other filters: scipy.signal takes ~0.7 s to import

    b, a = signal.butter(2, 2.0 * math.pi * bandwidth_hz, analog=True)
    num, den, _ = signal.cont2discrete((b, a), 1.0 / sample_rate_hz, method="foh")
    num, den = np.ravel(num) / den[0], np.ravel(den) / den[0]
    steady = signal.lfilter_zi(num, den)
    for array in (num, den, steady):
        array.setflags(write=False)
    return num, den, steady


def band_limit(values: NDArray[np.float64], bandwidth_hz: float, sample_rate_hz: float) -> NDArray[np.float64]:
    """``values`` (N x 3, samples at ``sample_rate_hz``) through a 2nd-order Butterworth low-pass of -3 dB
    at ``bandwidth_hz``, discretised exactly for an input linear between samples (first-order hold),
    in steady state on the first sample."""
    from scipy import signal

    num, den, steady = bandwidth_filter(bandwidth_hz, sample_rate_hz)
    return signal.lfilter(num, den, values, axis=0, zi=steady[:, None] * values[0])[0]


@dataclass(frozen=True)
class GyroClock:
    """When a gyro samples and which sample the host reads (step 3 of the module docstring); one power-up's.

    Host sample k is taken at t_k = k / ``host_rate_hz``. A digital gyro's
    sample n is of the rate at ``phase_s`` + n / ``update_rate_hz`` and can be
    read from ``latency_s`` after that; the host reads the newest it can. An
    analog gyro (``update_rate_hz`` None) is sampled by the host's ADC: its
    sample k is of the rate at t_k - ``latency_s``, read at t_k. Indices may be
    ints or int arrays.
    """

    host_rate_hz: float
    latency_s: float
    update_rate_hz: float | None = None
    phase_s: float = 0.0

    @classmethod
    def start(cls, spec: GyroSpec, host_rate_hz: float, rng: np.random.Generator) -> GyroClock:
        """A power-up's clock: a digital gyro's sampling phase is uniform over one update period, drawn from ``rng``."""
        if spec.update_rate_hz is None:
            return cls(host_rate_hz, spec.latency_s)
        return cls(host_rate_hz, spec.latency_s, spec.update_rate_hz, rng.uniform(0.0, 1.0 / spec.update_rate_hz))

    @property
    def rate_hz(self) -> float:
        """The gyro's own sample rate: its update rate, or the host's for an analog gyro."""
        return self.host_rate_hz if self.update_rate_hz is None else self.update_rate_hz

    def newest(self, host_index: Any) -> Any:
        """Index of the gyro sample the host reads at host sample ``host_index``."""
        if self.update_rate_hz is None:
            return host_index
        samples = (host_index / self.host_rate_hz - self.latency_s - self.phase_s) * self.update_rate_hz
        return np.floor(samples).astype(np.int64) if isinstance(samples, np.ndarray) else math.floor(samples)

    def time(self, sample_index: Any) -> Any:
        """Instant (s, host time) of the rate in gyro sample ``sample_index``."""
        if self.update_rate_hz is None:
            return sample_index / self.host_rate_hz - self.latency_s
        return self.phase_s + sample_index / self.update_rate_hz


DRAWS_PER_SAMPLE = 6  # standard normals per gyro sample: 3 drive the bias wander, then 3 white noise


@dataclass(frozen=True, eq=False)
class GyroPowerUp:
    """One power-up of a gyro read by a host (step 4's random terms and step 3's clock).

    :meth:`draw` takes, in this order, the clock phase (digital gyros), the
    turn-on bias and the wander's stationary start from the generator; after
    that each gyro sample takes ``DRAWS_PER_SAMPLE`` standard normals, in
    sample order. Both gyro models draw this way, so the same generator state
    gives the same errors whether a recording is filtered whole or read one
    sample at a time. The wander at sample 0 is the stationary start (that
    sample's drive is unused); at sample n it is ``wander_decay`` times that at
    n - 1 plus ``wander_drive_std`` times the drive.
    """

    clock: GyroClock
    turn_on_bias: NDArray[np.float64]   # rad/s, per sensing axis
    initial_wander: NDArray[np.float64]  # rad/s, the Gauss-Markov wander at the first sample
    wander_decay: float                 # per gyro sample
    wander_drive_std: float             # rad/s per unit drive
    noise_std: float                    # rad/s per gyro sample: N * sqrt(gyro sample rate)

    @classmethod
    def draw(cls, spec: GyroSpec, host_rate_hz: float, rng: np.random.Generator) -> Self:
        clock = GyroClock.start(spec, host_rate_hz, rng)
        turn_on = rng.normal(0.0, spec.bias_turn_on_rad_s, 3)
        initial = rng.normal(0.0, spec.bias_instability_rad_s, 3)
        decay = math.exp(-1.0 / (clock.rate_hz * spec.bias_correlation_time_s))
        return cls(clock=clock, turn_on_bias=turn_on, initial_wander=initial, wander_decay=decay,
                   wander_drive_std=spec.bias_instability_rad_s * math.sqrt(1.0 - decay * decay),
                   noise_std=spec.angle_random_walk_rad_s_per_sqrt_hz * math.sqrt(clock.rate_hz))


def power_series(x: Any, coefficients: tuple[float, ...]) -> Any:
    """Σ c_j x^j by Horner's rule, elementwise (numpy's ``polyval`` arithmetic, without its overhead)."""
    total = coefficients[-1] + 0.0 * x
    for c in coefficients[-2::-1]:
        total = c + total * x
    return total


@dataclass(frozen=True, eq=False)
class SensorUnit:
    """One manufactured unit of a three-axis sensor spec (any spec with ``misalignment_std_rad`` and
    ``scale_factor_error_std``): its fixed axis misalignment and scale-factor errors."""

    spec: Any
    unit_seed: int
    misalignment_matrix: NDArray[np.float64] = field(repr=False)  # rows: sensing axes in body coordinates
    scale_factor_errors: NDArray[np.float64] = field(repr=False)  # per sensing axis (fraction)

    @classmethod
    def draw(cls, spec: Any, *, unit_seed: int) -> Self:
        """The unit numbered ``unit_seed``: the same seed always gives the same unit."""
        axes, scale_errors = draw_axis_errors(unit_seed, spec.misalignment_std_rad, spec.scale_factor_error_std)
        return cls(spec=spec, unit_seed=unit_seed, misalignment_matrix=axes, scale_factor_errors=scale_errors)


@dataclass(frozen=True, eq=False)
class GyroUnit(SensorUnit):
    """One manufactured unit of a :class:`GyroSpec`."""

    spec: GyroSpec

    @cached_property
    def decoupling_matrix(self) -> NDArray[np.float64]:
        """The matrix that undoes the axis non-orthogonality, as the manufacturer supplies it (§3.5)."""
        return np.linalg.inv(self.misalignment_matrix)

    @cached_property
    def _gain(self) -> NDArray[np.float64]:
        return 1.0 + self.scale_factor_errors

    @cached_property
    def _nonlinearity(self) -> tuple[float, ...]:
        return tuple(float(c) for c in self.spec.nonlinearity_coefficients)

    @cached_property
    def full_scale_rad_s(self) -> float:
        """The largest reading: the input range, down to a whole quantisation step (an output code)."""
        limit, step = self.spec.input_range_rad_s, self.spec.quantisation_step_rad_s
        return math.floor(limit / step) * step if step > 0 and math.isfinite(limit) else limit

    def sense(self, true_body_rate_rad_s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Step 1: the rate along each sensing axis, for body rates (..., 3, rad/s)."""
        return true_body_rate_rad_s @ self.misalignment_matrix.T

    def report(self, sensed: NDArray[np.float64], bias: NDArray[np.float64],
               noise: NDArray[np.float64]) -> NDArray[np.float64]:
        """Steps 4 and 5 at the gyro's own samples: what it reports for the band-limited sensed rate
        ``sensed`` (rad/s) with its ``bias`` and white ``noise`` there: the scale-factor error and the
        nonlinearity, plus bias and noise, then that reported value saturated at the input range and
        quantised (never beyond :attr:`full_scale_rad_s`). Arrays (..., 3) over the sensing axes."""
        reported = sensed * self._gain + power_series(sensed, self._nonlinearity) + bias + noise
        top, step = self.full_scale_rad_s, self.spec.quantisation_step_rad_s
        reported = np.minimum(np.maximum(reported, -top), top)
        return np.round(reported / step) * step if step > 0 else reported

    def measure(
        self, true_body_rate_rad_s: ArrayLike, *, sample_rate_hz: float, rng: np.random.Generator
    ) -> NDArray[np.float64]:
        """Reported rates (N x 3, rad/s, sensing axes) at the input's instants, for true body rates (N x 3, rad/s).

        The true rates are point samples of a rate taken linear between them;
        the reported rates are what the host reads at those instants (held
        between the gyro's own updates).
        ``rng`` draws this power-up's clock phase, bias, bias wander and noise
        (:class:`GyroPowerUp`); same generator state, same result, and the
        same as :class:`rhex.sensing.gyro_stream.StreamingGyros` reading the
        rates one at a time (to 1e-12: its misalignment sums round in another order).
        Rates before the first sample are taken equal to it (the unit ran before the log began).
        """
        from scipy import signal

        spec = self.spec
        true_rate = three_axis_samples(true_body_rate_rad_s, sample_rate_hz, name="true body rates", plural=True)
        count = true_rate.shape[0]
        host_time = np.arange(count) / sample_rate_hz
        sensed = band_limit(self.sense(true_rate), spec.bandwidth_hz, sample_rate_hz)

        power = GyroPowerUp.draw(spec, sample_rate_hz, rng)
        newest = power.clock.newest(np.arange(count))
        held = newest - newest[0]
        sample_time = power.clock.time(newest[0] + np.arange(held[-1] + 1))
        at_samples = np.column_stack([np.interp(sample_time, host_time, sensed[:, axis]) for axis in range(3)])

        draws = rng.standard_normal((sample_time.size, DRAWS_PER_SAMPLE))
        drive = draws[:, :3] * power.wander_drive_std
        drive[0] = power.initial_wander
        bias = power.turn_on_bias + signal.lfilter([1.0], [1.0, -power.wander_decay], drive, axis=0)
        return self.report(at_samples, bias, draws[:, 3:] * power.noise_std)[held]
