"""The accelerometer in the control loop: the batch error model read one sample at a time, and its physics."""

import math

import numpy as np
import pytest

from rhex.sensing.accelerometer import ACCELEROMETER_PRESETS, AccelerometerUnit
from rhex.sensing.accelerometer_stream import StreamingAccelerometers, accelerometer_generator
from rhex.sensing.gyro_stream import DRAW_BLOCK, gyro_generator

FS = 1000.0   # Hz, the control rate


def recording(spec, count=2 * DRAW_BLOCK + 500):
    """Three axes past the range: a fast sine on x, a slow one on y, gravity and pronking-like stance peaks on z."""
    t = np.arange(count) / FS
    top = spec.range_m_s2
    return np.column_stack([1.2 * top * np.sin(2 * math.pi * 9.0 * t), 0.3 * top * np.sin(2 * math.pi * 1.3 * t),
                            9.81 + 0.8 * top * np.sin(2 * math.pi * 4.0 * t) ** 8])


@pytest.mark.parametrize("spec", ACCELEROMETER_PRESETS.values(), ids=lambda spec: spec.slug)
def test_streaming_readings_are_the_batch_model_sample_by_sample(spec):
    """Over more than two blocks of draws, a spec's unit (and the same unit given) reads as the batch model on the
    same generator, to 1e-12 of the range."""
    force = recording(spec)
    unit = AccelerometerUnit.draw(spec, unit_seed=0)
    batch = unit.measure(force, sample_rate_hz=FS, rng=np.random.default_rng(5))
    stream = StreamingAccelerometers([spec, unit], 1.0 / FS)
    for r in range(2):
        stream.power_up(r, np.random.default_rng(5))
    read = np.array([stream.read(np.stack([f, f])).copy() for f in force])
    for r in range(2):
        assert np.abs(read[:, r] - batch).max() <= 1e-12 * spec.range_m_s2
    # the element saturates before the output filter: past 1.2 times the range in, at most the 2nd-order
    # Butterworth's 4.3 % overshoot over it out
    assert np.abs(force).max() > 1.15 * spec.range_m_s2 and np.abs(read).max() <= 1.05 * spec.range_m_s2


def test_a_batch_reads_as_each_robot_alone_and_a_robot_left_out_keeps_its_reading():
    spec = ACCELEROMETER_PRESETS["mems-10g"]
    force = recording(spec, 300)
    both = StreamingAccelerometers([spec, spec], 1.0 / FS)
    alone = StreamingAccelerometers([spec], 1.0 / FS)
    for r in range(2):
        both.power_up(r, accelerometer_generator(r))
    alone.power_up(0, accelerometer_generator(1))
    for f in force[:200]:
        assert np.array_equal(both.read(np.stack([f, f]))[1], alone.read(f[None])[0])
    kept = both.readings[1].copy()
    for f in force[200:]:
        both.read(np.stack([f, f]), np.array([0]))
    assert np.array_equal(both.readings[1], kept)


def test_at_rest_the_reading_is_gravity_within_the_bias_and_noise():
    """Level and still, the mean reading is +g on z within a few turn-on bias stds (5 mg, chosen) and the noise
    is the data sheet's density over the output filter's noise bandwidth (1.11 B)."""
    spec = ACCELEROMETER_PRESETS["mems-10g"]
    stream = StreamingAccelerometers([spec], 1.0 / FS)
    stream.power_up(0, np.random.default_rng(0))
    read = np.array([stream.read(np.array([[0.0, 0.0, 9.81]]))[0].copy() for _ in range(4000)])
    assert np.abs(read.mean(axis=0) - [0.0, 0.0, 9.81]).max() < 4 * spec.bias_turn_on_m_s2 + 0.1 * 9.81 * 0.005
    noise = spec.noise_density_m_s2_per_sqrt_hz * math.sqrt(1.11 * spec.bandwidth_hz)
    assert read[500:, 0].std() == pytest.approx(noise, rel=0.15)


def test_its_noise_stream_is_apart_from_the_gyros_and_the_voltmeters():
    draws = [g.standard_normal(4) for g in (accelerometer_generator(7), gyro_generator(7), np.random.default_rng(7))]
    assert not np.allclose(draws[0], draws[1]) and not np.allclose(draws[0], draws[2])
    assert np.array_equal(accelerometer_generator(7).standard_normal(4), draws[0])


def test_an_accelerometer_read_before_its_power_up_is_refused():
    stream = StreamingAccelerometers([ACCELEROMETER_PRESETS["mems-2g"]], 1.0 / FS)
    with pytest.raises(ValueError, match="read before its power-up"):
        stream.read(np.zeros((1, 3)))


def test_fitted_to_a_standing_robot_it_reads_gravity():
    """The runner's readings (``Sensors.accelerometer``) of a robot standing still: +g up on the body's z axis
    within the unit's turn-on bias and misalignment, nothing along x."""
    from rhex.control.stand import HoldPosture
    from rhex.params import load_params
    from rhex.simulation import Simulation

    class Keep(HoldPosture):
        def step(self, sensors):
            readings.append(np.array(sensors.accelerometer, copy=True))
            return super().step(sensors)

    spec, readings = ACCELEROMETER_PRESETS["mems-10g"], []
    params = load_params(legs="four-bar")
    Simulation(params, "sagittal", seed=3, accelerometer=spec).run(Keep(), 1.5)
    mean = np.mean(readings[500:], axis=0)
    g = params.sim.gravity
    assert abs(mean[2] - g) < 4 * spec.bias_turn_on_m_s2 + 4 * spec.scale_factor_error_std * g
    assert abs(mean[0]) < 4 * spec.bias_turn_on_m_s2 + g * 4 * spec.misalignment_std_rad
