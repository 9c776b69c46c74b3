"""``rhex current validate`` through the real entry point: its outputs, and bad input refused."""

import csv
import json

import pytest

RUN_KEYS = {"rms_error_a", "rms_error_pct_fs", "regression_coefficient", "rms_error_corrected_pct_fs"}
FIGURES = {f"{run}_{kind}.png" for run in ("walking", "pronking") for kind in ("currents", "error_vs_current", "corrected")}


def test_validate_json_table_csv_and_figures(run, tmp_path):
    out = tmp_path / "cv"
    status, text, _ = run("current", "validate", "--duration", "1.5", "--out", out, "--json")
    assert status == 0
    result = json.loads(text)
    for name in ("walking", "pronking"):
        assert RUN_KEYS <= set(result[name])
        assert result[name]["rms_error_pct_fs"] == pytest.approx(10.0 * result[name]["rms_error_a"])
        assert result[name]["thesis"]["rms_error_pct_fs"] == {"walking": 6.8, "pronking": 8.7}[name]
    assert result["sensor"]["noise_rms_at_5a"] == pytest.approx(0.32)
    rows = list(csv.DictReader((out / "current_validation.csv").open()))
    assert [r["run"] for r in rows] == ["walking", "pronking"]
    assert float(rows[0]["RMS error (A)"]) == pytest.approx(result["walking"]["rms_error_a"])
    assert json.loads((out / "current_validation.json").read_text())["run"]["seed"] == 0
    assert all((out / f).stat().st_size > 1000 for f in FIGURES | {"sensor_noise.png"})
    status, text, _ = run("current", "validate", "--duration", "1.5", "--out", out)
    assert status == 0 and "walking" in text and "Error budget" in text and "thesis" in text


@pytest.mark.parametrize("argv, words", [
    (["--duration", "0"], ["--duration", "allowed"]),
    (["--duration", "nan"], ["--duration"]),
    (["--duration", "1e6"], ["--duration", "600"]),
    (["--seed", "-1"], ["--seed", "0 or more"]),
    (["--set", "motor.inductance=-1"], ["motor.inductance"]),
    (["--set", "motor.winding=3"], ["motor.winding"]),
])
def test_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, words):
    out = tmp_path / "never"
    refused(["current", "validate", *argv, "--out", out], words, out)


def test_out_that_is_a_file_is_refused(refused, tmp_path):
    out = tmp_path / "a_file"
    out.write_text("keep me")
    refused(["current", "validate", "--out", out], ["--out", "is a file"])
    assert out.read_text() == "keep me"
