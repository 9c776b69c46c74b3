"""A three-axis MEMS accelerometer error model, for fusing gravity with the gyro (thesis §3.8, "beyond the thesis").

The thesis gives no accelerometer figures: Fig. 42 only says its orbit is
"data double integrated from accelerometer data", and §3.8 lists "fusion of
attitude estimation data with accelerometer data" as future work. Every
number here is therefore chosen, and says why.

:meth:`AccelerometerUnit.measure` turns the true specific force (N x 3, m/s²,
body axes, gravity included: +g on the up axis at rest, as MuJoCo's
accelerometer reports it) into what the host reads at the same instants. The
chain, in physical order:

1. axis misalignment (rows: sensing axes in body coordinates) and a per-axis
   scale-factor error, both fixed for the unit;
2. a turn-on bias (constant over a run: no wander at the fixed temperature of
   §3.7) and white noise of the data sheet's noise density;
3. saturation of the sensing element at ± the range;
4. the output filter: a 2nd-order Butterworth low-pass at the bandwidth,
   discretised exactly for an input linear between samples;
5. quantisation by the host ADC.

The noise density D (m/s²/√Hz, one-sided, as accelerometer data sheets give
it) is white up to the Nyquist frequency of the input rate f: per-sample
standard deviation D·√(f/2) before the output filter and D·√(1.11·B) after it
(1.11·B is the noise bandwidth of a 2nd-order Butterworth of bandwidth B):
2.1 mg for the presets at 100 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rhex.errors import InputError
from rhex.sensing.gyro import SensorUnit, band_limit, three_axis_samples

STANDARD_GRAVITY = 9.80665  # m/s² per g (the unit "g" of data sheets; the robot's local g is params.sim.gravity)


@dataclass(frozen=True)
class AccelerometerSpec:
    """Data sheet of a three-axis accelerometer, SI units."""

    slug: str
    name: str
    range_m_s2: float                      # saturation, ± this
    noise_density_m_s2_per_sqrt_hz: float  # one-sided white-noise density
    bias_turn_on_m_s2: float               # std of each axis's bias at power-up (after the bench calibration)
    scale_factor_error_std: float          # std of each axis's scale-factor error (fraction)
    misalignment_std_rad: float            # std of each sensing axis's tilt towards each other axis
    bandwidth_hz: float                    # -3 dB of the 2nd-order Butterworth output filter
    quantisation_step_m_s2: float          # output resolution


def _mems_spec(slug: str, name: str, range_g: float) -> AccelerometerSpec:
    """An ADXL-class MEMS part of the thesis's era; only the range differs between the presets."""
    return AccelerometerSpec(
        slug=slug,
        name=name,
        range_m_s2=range_g * STANDARD_GRAVITY,
        # chosen: 200 µg/√Hz, typical of the analog MEMS accelerometers available then (ADXL202/210 class)
        noise_density_m_s2_per_sqrt_hz=200e-6 * STANDARD_GRAVITY,
        # chosen: 5 mg left after a six-position bench calibration; it tilts the gravity reference by 5e-3 rad (0.29°)
        bias_turn_on_m_s2=5e-3 * STANDARD_GRAVITY,
        scale_factor_error_std=0.005,         # chosen: 0.5 % left after the same calibration
        misalignment_std_rad=0.1 * math.pi / 180.0,  # chosen: 0.1°, the part soldered on the gyro's mounting block
        bandwidth_hz=100.0,                   # chosen: the output-filter capacitors set it; an anti-alias filter for the 1 kHz host
        # chosen: the 16-bit host ADC of the analog gyros, spanning the range
        quantisation_step_m_s2=2.0 * range_g * STANDARD_GRAVITY / 2**16,
    )


# chosen: ±10 g. The simulated 3D pronk (Table 7 gait, 1 kHz) peaks at 2.9 g in |a| and 2.6 g forward at
# stance; the real robot's harder feet and shell strikes can exceed that severalfold, and ±10 g keeps them unclipped.
MEMS_10G = _mems_spec("mems-10g", "MEMS accelerometer, ±10 g (ADXL210 class)", 10.0)
# chosen: the ±2 g range of the ADXL202 class, to show clipping: it saturates at every pronking stance.
MEMS_2G = _mems_spec("mems-2g", "MEMS accelerometer, ±2 g (ADXL202 class)", 2.0)

ACCELEROMETER_PRESETS: dict[str, AccelerometerSpec] = {spec.slug: spec for spec in (MEMS_10G, MEMS_2G)}


def accelerometer_preset(slug: str) -> AccelerometerSpec:
    """The preset named ``slug`` (mems-10g, mems-2g; case ignored)."""
    spec = ACCELEROMETER_PRESETS.get(slug.strip().lower())
    if spec is None:
        raise InputError(f"unknown accelerometer {slug!r}; allowed: {', '.join(ACCELEROMETER_PRESETS)}")
    return spec


@dataclass(frozen=True, eq=False)
class AccelerometerUnit(SensorUnit):
    """One manufactured unit of an :class:`AccelerometerSpec`."""

    spec: AccelerometerSpec

    def measure(
        self, true_specific_force_m_s2: ArrayLike, *, sample_rate_hz: float, rng: np.random.Generator
    ) -> NDArray[np.float64]:
        """Reported specific force (N x 3, m/s², sensing axes) for the true one (N x 3, m/s², body axes).

        ``rng`` draws this power-up's bias and the noise; same generator state, same result.
        The output filter starts in steady state on the first sample.
        """
        spec = self.spec
        force = three_axis_samples(true_specific_force_m_s2, sample_rate_hz, name="specific force", plural=False)
        sensed = (force @ self.misalignment_matrix.T) * (1.0 + self.scale_factor_errors)
        sensed += rng.normal(0.0, spec.bias_turn_on_m_s2, 3)
        sensed += rng.standard_normal(sensed.shape) * (spec.noise_density_m_s2_per_sqrt_hz * math.sqrt(0.5 * sample_rate_hz))
        np.clip(sensed, -spec.range_m_s2, spec.range_m_s2, out=sensed)
        filtered = band_limit(sensed, spec.bandwidth_hz, sample_rate_hz)
        step = spec.quantisation_step_m_s2
        return np.round(filtered / step) * step

