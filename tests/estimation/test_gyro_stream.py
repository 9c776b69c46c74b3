"""The gyro in the control loop: the batch error model read one sample at a time, and its physics."""

import dataclasses
import math

import numpy as np
import pytest

from rhex.sensing.gyro import ENC_03J, PRESETS, RD2100, VG941_3D, GyroUnit
from rhex.sensing.gyro_stream import DRAW_BLOCK, ROBOT_UNIT_SEED, StreamingGyros

FS = 1000.0   # Hz, the control rate
QUIET = dict(angle_random_walk_rad_s_per_sqrt_hz=0.0, bias_turn_on_rad_s=0.0, bias_instability_rad_s=0.0,
             scale_factor_error_std=0.0, nonlinearity_of_full_scale=0.0, misalignment_std_rad=0.0)


def stream(gyro, rates, seed):
    g = StreamingGyros([gyro], 1.0 / FS)
    g.power_up(0, np.random.default_rng(seed))
    return np.array([g.read(rate[None])[0].copy() for rate in rates])


def recording(spec, count=11_000):
    """Three axes of motion reaching past the input range: a slow sweep, a fast sine and a square wave."""
    t = np.arange(count) / FS
    full = spec.input_range_rad_s
    return np.column_stack([1.3 * full * np.sin(2 * math.pi * 1.7 * t),
                            0.5 * full * np.sin(2 * math.pi * 13.0 * t + 1.0),
                            0.2 * full * np.sign(np.sin(2 * math.pi * 3.0 * t))])


# every Table 4 preset (digital 279 Hz / 1 kHz / ±500 °/s, digital 100 Hz / 100 Hz, analog 7 Hz / ±80 °/s,
# analog 50 Hz / ±300 °/s), and a made-up one: gyro faster than the host, a latency off the 1 ms grid and a
# bias wander that moves within the recording
FAST = dataclasses.replace(VG941_3D, slug="fast", update_rate_hz=2500.0, latency_s=0.0123, bandwidth_hz=300.0,
                           bias_instability_rad_s=0.02, bias_correlation_time_s=0.2)


@pytest.mark.parametrize("spec", [*PRESETS.values(), FAST], ids=lambda spec: spec.slug)
def test_streaming_readings_are_the_batch_model_sample_by_sample(spec):
    rates = recording(spec)
    unit = GyroUnit.draw(spec, unit_seed=2)
    batch = unit.measure(rates, sample_rate_hz=FS, rng=np.random.default_rng(5))
    streamed = stream(unit, rates, seed=5)
    np.testing.assert_allclose(streamed, batch, rtol=0.0, atol=1e-12)
    assert np.count_nonzero(np.abs(batch[:, 0]) == unit.full_scale_rad_s) > 100       # saturation exercised
    updates = np.count_nonzero(np.diff(batch[:, 1]))
    assert updates > DRAW_BLOCK                                                      # past a block of draws
    held = rates.shape[0] / FS * min(spec.update_rate_hz or FS, FS)               # new readings: the update hold
    assert 0.99 * held - 2 <= updates <= held + 1
    assert np.any(streamed != stream(unit, rates, seed=6))


def test_a_spec_alone_fits_the_robots_one_unit():
    rates = recording(VG941_3D, count=500)
    np.testing.assert_array_equal(stream(VG941_3D, rates, seed=1),
                                  stream(GyroUnit.draw(VG941_3D, unit_seed=ROBOT_UNIT_SEED), rates, seed=1))


def test_a_rate_step_shows_the_vg941_11_ms_apparent_delay():
    """§3.6's 11 ms: the step's area delay sum(step - reading) dt / step, over gyro clock phases (a seed each).
    Each lies between the latency plus the filter's delay and that plus one update period (the hold)."""
    spec = dataclasses.replace(VG941_3D, **QUIET, quantisation_step_rad_s=1e-12)
    step, k0, count = 1.0, 100, 200
    rates = np.zeros((count, 3))
    rates[k0:, 1] = step
    filter_delay = math.sqrt(2.0) / (2.0 * math.pi * spec.bandwidth_hz)
    delays = []
    for seed in range(200):
        read = stream(spec, rates, seed)[:, 1]
        first = np.flatnonzero(read)[0]          # the input ramps up from row k0 - 1
        assert first >= k0 - 1 + spec.latency_s * FS and first <= k0 + (spec.latency_s + 1 / spec.update_rate_hz) * FS + 1
        assert read[-1] == pytest.approx(step, abs=1e-9)
        delay = np.sum(rates[:, 1] - read) / FS / step
        assert spec.latency_s + filter_delay - 1e-4 < delay < spec.latency_s + filter_delay + 1 / spec.update_rate_hz + 1e-4
        delays.append(delay)
    assert np.mean(delays) == pytest.approx(0.011, abs=2e-4)      # measured 11.01 ms


def test_the_reported_rate_saturates_at_the_range_whatever_the_scale_factor():
    spec = dataclasses.replace(VG941_3D, **QUIET)
    full = spec.input_range_rad_s
    rates = np.tile([2.0 * full, 0.97 * full, -0.9 * full], (100, 1))
    for error in (0.05, -0.05):
        unit = GyroUnit(spec=spec, unit_seed=0, misalignment_matrix=np.eye(3), scale_factor_errors=np.full(3, error))
        read = stream(unit, rates, seed=0)[-1]
        gain = 1.0 + error
        assert read[0] == full                                              # above the range: the range
        # 0.97 FS reported as 1.02 FS reads the range; reported as 0.92 FS it is not clipped
        assert read[1] == (full if gain > 1 else pytest.approx(0.97 * gain * full, abs=spec.quantisation_step_rad_s))
        assert read[2] == pytest.approx(-0.9 * gain * full, abs=spec.quantisation_step_rad_s)
    # an analog gyro whose ADC step does not divide its range: the top code, never above the range
    unit = GyroUnit.draw(ENC_03J, unit_seed=0)
    read = stream(unit, np.tile([3.0 * ENC_03J.input_range_rad_s, 0.0, 0.0], (100, 1)), seed=0)
    assert read[-1, 0] == unit.full_scale_rad_s
    assert ENC_03J.input_range_rad_s - ENC_03J.quantisation_step_rad_s < unit.full_scale_rad_s <= ENC_03J.input_range_rad_s


def test_a_batch_of_robots_reads_as_each_robot_alone_to_the_bit():
    """Robots with their own units (digital and analog), seeds and turns to read: robot r's readings do not
    depend on the others', nor on the periods it was not read in (its host samples are those it was read at)."""
    specs = [VG941_3D, ENC_03J, FAST, VG941_3D]
    units = [GyroUnit.draw(spec, unit_seed=r) for r, spec in enumerate(specs)]
    rates = [recording(spec, count=3 * DRAW_BLOCK) * (1.0 + 0.1 * r) for r, spec in enumerate(specs)]
    skip = [np.zeros(3 * DRAW_BLOCK, dtype=bool)] * 3 + [np.arange(3 * DRAW_BLOCK) % 3 == 1]
    batch = StreamingGyros(units, 1.0 / FS)
    for r in range(len(units)):
        batch.power_up(r, np.random.default_rng(10 + r))
    read = [[] for _ in units]
    for k in range(3 * DRAW_BLOCK):
        ids = np.array([r for r in range(len(units)) if not skip[r][k]])
        now = batch.read(np.array([rates[r][k] for r in range(len(units))]), ids)
        for r in ids:
            read[r].append(now[r].copy())
    for r, unit in enumerate(units):
        alone = stream(unit, rates[r][~skip[r]], seed=10 + r)
        np.testing.assert_array_equal(np.array(read[r]), alone)
    with pytest.raises(ValueError, match="before its power-up"):
        StreamingGyros([VG941_3D] * 2, 1.0 / FS).read(np.zeros((2, 3)))


def test_a_gyro_ahead_of_its_input_is_refused():
    with pytest.raises(ValueError, match="latency"):
        StreamingGyros([dataclasses.replace(RD2100, latency_s=-1e-3)], 1.0 / FS)
