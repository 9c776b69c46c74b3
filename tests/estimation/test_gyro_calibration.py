"""§3.6's rotary-stage calibration: the stage log, each pipeline step, the fit against simulation truth, the file."""

import json
import math

import numpy as np
import pytest

from rhex.errors import InputError
from rhex.estimation.calibration import (
    CalibrationSettings,
    estimate_time_shift,
    steady_samples,
    zero_phase_lowpass,
)
from rhex.estimation.calibration_file import load_calibration, robot_calibration, save_calibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.experiments.rotary_stage import StageSettings, calibrate_on_rotary_stage, manual_speed_profile, run_rotary_stage
from rhex.sensing.gyro import DEG, VG941_3D, GyroUnit
from rhex.sensing.gyro_stream import ROBOT_UNIT_SEED

PERIOD = 1e-3


@pytest.fixture(scope="module")
def unit():
    return GyroUnit.draw(VG941_3D, unit_seed=3)


@pytest.fixture(scope="module")
def calibrated(unit):
    return calibrate_on_rotary_stage(unit, rng=np.random.default_rng(5))


def test_manual_sweep_spans_the_range_with_held_levels_and_is_seeded():
    peak = 480 * DEG
    rate = manual_speed_profile(peak_rate_rad_s=peak, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(rate, manual_speed_profile(peak_rate_rad_s=peak, rng=np.random.default_rng(0)))
    assert rate.min() == pytest.approx(-peak, rel=0.05) and rate.max() == pytest.approx(peak, rel=0.05)
    assert rate[0] == 0.0 and rate[-1] == 0.0
    acceleration = np.abs(np.gradient(rate, PERIOD))
    assert np.mean(acceleration < 50 * DEG) > 0.6  # mostly held speeds
    assert acceleration.max() < 5000 * DEG  # ramps, not jumps


def test_stage_log_encoder_and_temperature(unit):
    settings = StageSettings()
    log = run_rotary_stage(unit, stage_axis=1, rng=np.random.default_rng(1), settings=settings)
    assert np.allclose(np.diff(log.time_s), 1.0 / settings.sample_rate_hz)  # §3.6: 1000 samples/s
    count = 2 * math.pi / settings.encoder_counts_per_rev
    true_angle = np.concatenate([[0.0], np.cumsum(0.5 * (log.true_stage_rate_rad_s[1:] + log.true_stage_rate_rad_s[:-1]) * PERIOD)])
    assert np.all((true_angle - log.encoder_angle_rad >= -1e-9) & (true_angle - log.encoder_angle_rad < count + 1e-9))
    np.testing.assert_allclose(log.encoder_angle_rad / count, np.round(log.encoder_angle_rad / count), atol=1e-6)
    assert settings.room_temperature_c <= log.temperature_c.min() <= log.temperature_c.max() <= settings.room_temperature_c + settings.self_heating_c
    off_axis = log.gyro_rate_rad_s[:, [0, 2]]
    assert np.abs(off_axis).max() < 0.05 * np.abs(log.gyro_rate_rad_s[:, 1]).max()  # only misalignment leaks


def test_time_shift_of_a_known_delay_is_recovered():
    reference = manual_speed_profile(peak_rate_rad_s=3.0, rng=np.random.default_rng(2), settings=StageSettings())
    t = np.arange(reference.size) * PERIOD
    delayed = np.interp(t - 0.0073, t, reference) + np.random.default_rng(3).normal(0.0, 0.003, t.size)
    shift = estimate_time_shift(delayed, reference, sample_period_s=PERIOD, max_shift_s=0.05, smoothing_cutoff_hz=10.0)
    assert shift == pytest.approx(0.0073, abs=2.5e-4)
    exact = estimate_time_shift(np.interp(t - 0.0073, t, reference), reference, sample_period_s=PERIOD, max_shift_s=0.05, smoothing_cutoff_hz=10.0)
    assert exact == pytest.approx(0.0073, abs=2e-6)


def test_rapid_changes_are_removed_and_holds_kept():
    rate = manual_speed_profile(peak_rate_rad_s=8.0, rng=np.random.default_rng(4))
    settings = CalibrationSettings()
    keep = steady_samples(rate, sample_period_s=PERIOD, settings=settings)
    acceleration = np.abs(np.gradient(rate, PERIOD))
    assert not np.any(keep & (acceleration > 2 * settings.max_rate_change_rad_s2))
    assert 0.4 < np.mean(keep) < 0.9


def test_zero_phase_lowpass_does_not_delay():
    t = np.arange(5000) * PERIOD
    slow = np.sin(2 * math.pi * 2.0 * t)
    filtered = zero_phase_lowpass(slow + 0.1 * np.sin(2 * math.pi * 200.0 * t), sample_period_s=PERIOD, cutoff_hz=50.0, order=4)
    np.testing.assert_allclose(filtered[500:-500], slow[500:-500], atol=2e-3)


def test_pipeline_finds_the_11_ms_and_shrinks_the_error_as_fig_34(calibrated):
    calibration, residuals = calibrated
    shifts = np.array([fit.time_shift_s for fit in calibration.axes])
    assert np.all(np.abs(shifts - 0.011) < 1.5e-3)  # §3.6: "time shifted by 11 ms"
    assert abs(shifts.mean() - 0.011) < 7e-4
    for fit, axis_residuals in zip(calibration.axes, residuals):
        assert fit.residual_before_rms_rad_s > 5 * DEG  # Table 4: 10 % FS nonlinearity before
        assert fit.residual_after_rms_rad_s < 0.5 * DEG
        assert fit.residual_after_rms_rad_s < fit.residual_before_rms_rad_s / 30
        assert axis_residuals.error_after_rad_s.size == fit.samples_fitted > 30_000
        assert len(fit.error_polynomial) == 6  # degree 5


def test_calibration_corrects_an_independent_sweep_against_the_true_rate(unit, calibrated):
    calibration, _ = calibrated
    interface = GyroInterface.from_calibration(calibration)
    for axis in range(3):
        log = run_rotary_stage(unit, stage_axis=axis, rng=np.random.default_rng(20 + axis))
        truth = np.interp(log.time_s - 0.011, log.time_s, log.true_stage_rate_rad_s)  # the gyro's 11 ms delay
        steady = steady_samples(log.true_stage_rate_rad_s, sample_period_s=PERIOD, settings=CalibrationSettings())
        corrected = interface.correct(log.gyro_rate_rad_s)[steady, axis] - truth[steady]
        uncorrected = GyroInterface(decoupling_matrix=unit.decoupling_matrix).decouple(log.gyro_rate_rad_s)[steady, axis] - truth[steady]
        assert np.sqrt(np.mean(corrected**2)) < 0.15 * DEG
        assert np.sqrt(np.mean(uncorrected**2)) > 50 * np.sqrt(np.mean(corrected**2))


def test_calibration_is_deterministic(unit, calibrated):
    again, _ = calibrate_on_rotary_stage(unit, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(again.error_polynomials, calibrated[0].error_polynomials)


def test_the_robots_calibration_file_is_its_own_units_calibration():
    """The file the closed loop loads is the rotary-stage calibration of the unit the simulated robot carries,
    as ``rhex gyro calibrate --gyro vg941-3d`` (seed 0) makes it: regenerated here, it agrees."""
    shipped = robot_calibration()
    again, _ = calibrate_on_rotary_stage(GyroUnit.draw(VG941_3D, unit_seed=ROBOT_UNIT_SEED), rng=np.random.default_rng(0))
    assert (shipped.gyro, shipped.unit_seed) == ("vg941-3d", ROBOT_UNIT_SEED)
    np.testing.assert_allclose(shipped.decoupling_matrix, again.decoupling_matrix, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(shipped.error_polynomials, again.error_polynomials, rtol=1e-9, atol=1e-15)


def test_calibration_file_round_trip(tmp_path, calibrated):
    calibration, _ = calibrated
    path = tmp_path / "sub" / "cal.json"
    save_calibration(calibration, path)
    loaded = load_calibration(path)
    np.testing.assert_array_equal(loaded.error_polynomials, calibration.error_polynomials)
    np.testing.assert_array_equal(loaded.decoupling_matrix, calibration.decoupling_matrix)
    assert loaded.axes == calibration.axes and loaded.gyro == "vg941-3d" and loaded.unit_seed == 3
    rates = np.random.default_rng(0).normal(0.0, 3.0, (100, 3))
    np.testing.assert_array_equal(
        GyroInterface.from_calibration(loaded).correct(rates), GyroInterface.from_calibration(calibration).correct(rates)
    )


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda p: "{not json", "not JSON"),
        (lambda p: json.dumps({**p, "format": "other"}), "is not a rhex-gyro-calibration file"),
        (lambda p: json.dumps({**p, "version": 9}), "version 9"),
        (lambda p: json.dumps({**p, "decoupling_matrix": [[1, 0], [0, 1]]}), "shape"),
        (lambda p: json.dumps({**p, "axes": p["axes"][:2]}), "x, y, z"),
        (lambda p: json.dumps({**p, "axes": [{**p["axes"][0], "error_polynomial": [0, "a"]}] + p["axes"][1:]}), "error_polynomial"),
        (lambda p: json.dumps({**p, "axes": [{**p["axes"][0], "time_shift_s": None}] + p["axes"][1:]}), "time_shift_s"),
    ],
)
def test_bad_calibration_files_raise_input_error(tmp_path, calibrated, edit, message):
    good = tmp_path / "good.json"
    save_calibration(calibrated[0], good)
    bad = tmp_path / "bad.json"
    bad.write_text(edit(json.loads(good.read_text())))
    with pytest.raises(InputError, match=message):
        load_calibration(bad)
    with pytest.raises(InputError, match="does not exist"):
        load_calibration(tmp_path / "missing.json")
