"""``rhex gyro`` through the real entry point: presets, calibration, integration, and bad input refused."""

import csv
import json
import math

import numpy as np
import pytest


def write_figure_31_log(path, unit="dps"):
    scale = 1.0 if unit == "dps" else math.pi / 180
    rows = ["# Fig. 31: roll 45 deg, then yaw -90 deg", f"time_s,rate_x_{unit},rate_y_{unit},rate_z_{unit}"]
    for k in range(2001):
        roll, yaw = (45.0, 0.0) if k < 1000 else (0.0, -90.0)
        rows.append(f"{k / 1000:.3f},{roll * scale},0,{yaw * scale}")
    path.write_text("\n".join(rows) + "\n")


def test_presets_table_and_json(run):
    status, out, _ = run("gyro", "presets")
    assert status == 0
    for slug in ("enc-03j", "env-05h", "rd2100", "vg941-3d"):
        assert slug in out
    status, out, _ = run("gyro", "presets", "--json")
    presets = {p["slug"]: p for p in json.loads(out)}
    assert presets["vg941-3d"]["update_rate_hz"] == 279.0
    assert presets["vg941-3d"]["input_range_rad_s"] == pytest.approx(500 * math.pi / 180)


def test_calibrate_writes_the_file_the_interface_loads(run, tmp_path):
    out_file, figure = tmp_path / "cal.json", tmp_path / "fig34.png"
    status, out, _ = run("gyro", "calibrate", "--gyro", "vg941-3d", "--out", out_file, "--figure", figure, "--json")
    assert status == 0
    result = json.loads(out)
    assert [a["axis"] for a in result["axes"]] == ["x", "y", "z"]
    for axis in result["axes"]:
        assert abs(axis["time_shift_ms"] - 11.0) < 1.5
        assert axis["residual_after_rms_dps"] < axis["residual_before_rms_dps"] / 30
    assert json.loads(out_file.read_text())["format"] == "rhex-gyro-calibration"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    status, table, _ = run("gyro", "calibrate", "--gyro", "RD2100", "--out", tmp_path / "rd.json")
    assert status == 0 and "after rms (°/s)" in table


def test_unknown_gyro_exits_2_listing_names_and_writes_nothing(refused, tmp_path):
    refused(["gyro", "calibrate", "--gyro", "vg941", "--out", tmp_path / "cal.json"],
            ["unknown gyro 'vg941'; allowed: enc-03j, env-05h, rd2100, vg941-3d"])
    assert list(tmp_path.iterdir()) == []


def test_integrate_figure_31_log(run, tmp_path):
    log, out_file = tmp_path / "fig31.csv", tmp_path / "attitude.csv"
    write_figure_31_log(log, unit="radps")
    status, out, _ = run("gyro", "integrate", "--log", log, "--out", out_file, "--json")
    assert status == 0
    summary = json.loads(out)
    assert summary["samples"] == 2001
    np.testing.assert_allclose([summary["final_roll_deg"], summary["final_pitch_deg"], summary["final_yaw_deg"]], [0, 45, -90], atol=1e-9)
    with out_file.open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["time_s", "roll_deg", "pitch_deg", "yaw_deg", "q_x", "q_y", "q_z", "q_w"]
    assert len(rows) == 2001 and float(rows[1000]["roll_deg"]) == pytest.approx(45.0)
    assert np.linalg.norm([float(rows[-1][c]) for c in ("q_x", "q_y", "q_z", "q_w")]) == pytest.approx(1.0, abs=1e-15)


def test_integrate_with_a_calibration_and_an_initial_attitude(run, tmp_path):
    log = tmp_path / "still.csv"
    log.write_text("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,0,0,0\n0.5,0,0,0\n1.0,0,0,0\n")
    status, _, _ = run("gyro", "calibrate", "--gyro", "vg941-3d", "--out", tmp_path / "cal.json")
    assert status == 0
    status, out, _ = run("gyro", "integrate", "--log", log, "--out", tmp_path / "att.csv", "--calibration", tmp_path / "cal.json",
                         "--initial-rpy-deg", 10, -20, 30, "--json")
    summary = json.loads(out)
    # a still log: only the polynomial's constant term (the calibration-day bias, below 0.1 °/s) moves the attitude
    np.testing.assert_allclose([summary["final_roll_deg"], summary["final_pitch_deg"], summary["final_yaw_deg"]], [10, -20, 30], atol=0.1)


@pytest.mark.parametrize(
    ("log_text", "extra", "message"),
    [
        ("time_s,rate_x,rate_y,rate_z\n0,1,2,3\n0.1,1,2,3\n", [], "line 1: column 'rate_x' has no known unit"),
        ("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,1,2,3\n0.1,nan,2,3\n", [], "line 3"),
        ("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,1,2,3\n-0.1,1,2,3\n", [], "line 3: time_s = -0.1 does not increase"),
        ("time_s,rate_x_dps,rate_y_dps\n0,1,2\n0.1,1,2\n", [], "need rate_z_dps"),
        ("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,1,2,3\n0.1,1,2,3\n", ["--calibration", "missing.json"], "does not exist"),
        ("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,1,2,3\n0.1,1,2,3\n", ["--initial-rpy-deg", "0", "95", "0"], "pitch within"),
    ],
)
def test_bad_logs_exit_2_with_the_line_and_write_nothing(refused, tmp_path, log_text, extra, message):
    log = tmp_path / "log.csv"
    log.write_text(log_text)
    out_file = tmp_path / "out" / "attitude.csv"
    extra = [str(tmp_path / e) if e.endswith(".json") else e for e in extra]
    # the file's folder is not created either
    refused(["gyro", "integrate", "--log", log, "--out", out_file, *extra], [message], out_file.parent)


def test_quaternion_and_direction_cosine_methods_agree_on_a_constant_rate(run, tmp_path):
    """A constant 30 deg/s roll for 2 s ends at 60 deg of roll by both of §3.4's methods."""
    t = np.arange(0, 2.001, 0.001)
    log = tmp_path / "g.csv"
    log.write_text("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n" + "".join(f"{x:.3f},30,0,0\n" for x in t))
    for method in ("quaternion", "dcm"):
        out = tmp_path / f"{method}.csv"
        assert run("gyro", "integrate", "--log", log, "--out", out, "--method", method)[0] == 0
        last = out.read_text().strip().splitlines()[-1].split(",")
        assert abs(float(last[1]) - 60.0) < 1e-6, (method, last)
