"""The §3.7 trial harness and ``rhex attitude-trials``, on short 3D runs."""

import csv
import json
import math

import numpy as np
import pytest

from rhex.cli.main import build_parser
from rhex.control import Controller, HoldPosture
from rhex.estimation.integrators import integrate_quaternion
from rhex.experiments.attitude_trials import (
    VARIANTS,
    AttitudeTrialSettings,
    TrialTruth,
    attitude_errors,
    attitude_trials,
    room_trial_logs,
)
from rhex.params import RobotParams
from rhex.simulation import Simulation

DEG = math.pi / 180


class Rocking(Controller):
    """A scripted leg motion: the front hips (legs 1, 4) swing ±30° at 1.5 Hz, raising and lowering the nose."""

    name = "rocking"

    def __init__(self):
        super().__init__()
        self.hold = HoldPosture()
        self.times = []
        self.resets = 0

    def reset(self, sensors):
        self.resets += 1

    def step(self, sensors):
        self.times.append(sensors.time)
        front = np.array([1.0, 0.0, 0.0, 1.0, 0.0, 0.0])
        self.hold.target = front * 30 * DEG * math.sin(2 * math.pi * 1.5 * sensors.time)
        return self.hold.step(sensors)


def test_room_trial_log_rests_then_hands_over_with_the_motion_clock_at_zero():
    params = RobotParams()
    made = []

    def factory(p, duration_s, seed):
        made.append((p, duration_s, seed))
        made.append(Rocking())
        return made[-1]

    log, = room_trial_logs(params, 1.5, [7], controller_factory=factory, rest_s=1.0)
    rocking = made[1]
    assert made[0] == (params, 1.5, 7)
    assert log.complete and log.n == 2500
    assert rocking.resets == 1 and rocking.times[0] == pytest.approx(0.0) and len(rocking.times) == 1500
    rates = log.imu[: log.n, 0:3]
    assert np.max(np.abs(rates[500:1000])) < 0.01 * np.max(np.abs(rates[1000:]))   # still, then rocking

    truth = TrialTruth.from_log(log)
    wxyz = log.qpos[: log.n, 3:7]
    assert np.array_equal(truth.attitude_xyzw, np.column_stack([wxyz[:, 1:], wxyz[:, 0]]))   # MuJoCo scalar-first → [x, y, z, w]
    integrated = integrate_quaternion(truth.body_rate_rad_s, sample_period_s=truth.sample_period_s,
                                      initial_quaternion_xyzw=truth.attitude_xyzw[0])
    aligned = np.max(np.abs(attitude_errors(integrated, truth.attitude_xyzw)))
    # MuJoCo senses half a period before the logged state: row k + 1 is the rate over [t_k, t_(k+1)), row k lags.
    lagging = integrate_quaternion(log.imu[: log.n - 1, 0:3], sample_period_s=log.period,
                                   initial_quaternion_xyzw=truth.attitude_xyzw[0])
    assert aligned < 0.05 * DEG
    assert aligned < 0.5 * np.max(np.abs(attitude_errors(lagging, truth.attitude_xyzw)))
    assert np.max(np.abs(attitude_errors(truth.attitude_xyzw, truth.attitude_xyzw))) == 0.0


def test_trial_truth_needs_a_3d_log():
    log = Simulation(RobotParams(), "sagittal").run(HoldPosture(), 0.01)
    with pytest.raises(ValueError, match="3D"):
        TrialTruth.from_log(log)


def test_pronking_trials_report_table5_statistics_and_saturation():
    settings = AttitudeTrialSettings(gyro="env-05h,vg941-3d", trials=2, duration_short=5.0, duration_long=20.0,
                                     controller="pronk")
    assert settings.leg_set() == "four-bar"                               # the pronking legs, the default for a pronk
    trials = attitude_trials(RobotParams(), settings)
    result, curves = trials.to_json(), trials.curves
    assert result["motion"] == "pronk" and list(result["gyros"]) == ["env-05h", "vg941-3d"]
    assert [t["duration_s"] for t in result["trials"]["short"]] == [5.0, 5.0]
    assert result["spec_limit_deg"] == pytest.approx(0.25)
    for slug in ("env-05h", "vg941-3d"):
        gyro = result["gyros"][slug]
        for variant in VARIANTS:
            for length, duration in (("short", 5.0), ("long", 20.0)):
                entry = gyro[variant][length]
                assert entry["duration_s"] == duration
                assert {"pitch_rms_deg", "yaw_rms_deg", "roll_rms_deg", "tilt_rms_deg", "pitch_max_deg"} <= set(entry)
            assert isinstance(gyro[variant]["failure_reasons"], list)
            assert gyro[variant]["meets_spec"] in (True, False)
        assert set(curves[slug]["long"]) == set(VARIANTS) | {"time_s"}
    env = result["gyros"]["env-05h"]
    # The Table 7 pronk pitches at well over the ENV-05H's ±80 °/s: saturation, read off the true rates, is the reason.
    assert env["saturation"]["short"]["fraction"] > 0.01
    assert max(env["saturation"]["short"]["peak_dps"]) > 80.0
    assert env["uncalibrated"]["meets_spec"] is False
    assert any("range:" in reason for reason in env["uncalibrated"]["failure_reasons"])
    # Over the 20 s trial the fusion keeps the ENV-05H's tilt far below the integration's (measured 4.9 against
    # 74 deg at the end; over the 5 s trials the two are alike, the windowed gravity update needs time).
    assert env["fusion"]["long"]["tilt_rms_deg"] < 0.2 * env["calibrated"]["long"]["tilt_rms_deg"]
    # The floor: integrating the true rates.
    assert result["reference"]["short"]["pitch_rms_deg"] < 0.1


def test_the_command_defaults_to_the_section_3_7_protocol_of_the_library():
    """Without options ``rhex attitude-trials`` is §3.7's protocol, which no other test runs (it takes minutes): every
    gyro, ten one-minute trials and one ten-minute one, the room pronk (the command takes its trials from
    AttitudeTrialSettings())."""
    args = build_parser().parse_args(["attitude-trials"])
    assert (args.gyro, args.trials, args.duration_short, args.duration_long, args.controller) == ("all", 10, 60.0, 600.0, "pronk-room")
    library = AttitudeTrialSettings()
    assert library.long_trials == 1 and library.spec_limit_deg() == 3.0          # 3 deg per minute, one minute


def test_cli_writes_json_csv_and_figure(run, tmp_path):
    out = tmp_path / "trials"
    status, stdout, _ = run("attitude-trials", "--gyro", "vg941-3d", "--trials", 2, "--duration-short", 1,
                            "--duration-long", 2, "--controller", "stand", "--json", "--out", out)
    assert status == 0
    result = json.loads(stdout)
    gyro = result["gyros"]["vg941-3d"]
    for variant in ("uncalibrated", "calibrated", "fusion"):
        for length in ("short", "long"):
            assert {"pitch_rms_deg", "yaw_rms_deg"} <= set(gyro[variant][length])
        assert "failure_reasons" in gyro[variant]
    # Standing still, the integrated VG941-3D meets 3°/min (0.05° in 1 s); the fusion's tilt is the accelerometer's
    # (its 5 mg bias is 0.3° per axis), which misses that over 1 s but stays within 1°.
    assert gyro["uncalibrated"]["meets_spec"] and gyro["calibrated"]["meets_spec"]
    assert gyro["fusion"]["short"]["tilt_rms_deg"] < 1.0
    assert json.loads((out / "attitude_trials.json").read_text())["motion"] == "stand"
    with (out / "attitude_trials.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["variant"] for r in rows] == list(VARIANTS) and "pitch_short_rms_deg" in rows[0]
    assert (out / "error_growth.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    status, table, _ = run("attitude-trials", "--gyro", "vg941-3d", "--trials", 1, "--duration-short", 1,
                           "--duration-long", 1, "--controller", "stand", "--out", tmp_path / "table")
    assert status == 0 and "pitch_short_rms_deg" in table and "Table 5" in table


@pytest.mark.parametrize("argv, message", [
    (["--gyro", "vg941"], "unknown gyro 'vg941'; allowed: enc-03j, env-05h, rd2100, vg941-3d"),
    (["--gyro", "vg941-3d,rd"], "--gyro: unknown gyro 'rd'"),
    (["--trials", "0"], "--trials = 0 is out of range; allowed: whole number >= 1 and <= 100"),
    (["--duration-short", "-1"], "--duration-short = -1 s is out of range"),
    (["--duration-long", "nan"], "--duration-long = nan is not a finite number"),
    (["--accelerometer", "adxl"], "unknown accelerometer 'adxl'"),
    (["--seed", "-2"], "--seed: '-2' is not a seed; allowed: a whole number, 0 or more"),
    (["--controller", "pronk", "--duration-short", "1.5"], "--duration-short = 1.5 s is too short"),
])
def test_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, message):
    out = tmp_path / "trials"
    refused(["attitude-trials", *argv, "--out", out], [message], out)
