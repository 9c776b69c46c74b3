"""``rhex drive`` command line: tables, JSON, and bad input → ``rhex: error: ...`` with exit status 2."""

import json

import pytest


@pytest.mark.parametrize("name", ["pwm", "filter", "heatsink"])
def test_help_exits_zero(run, name, capsys):
    with pytest.raises(SystemExit) as exc:
        run("drive", name, "--help")
    assert exc.value.code == 0
    assert "--json" in capsys.readouterr().out


def test_filter_json_reproduces_eq11_and_table_2_layout(run):
    status, out, err = run("drive", "filter", "--json")
    assert status == 0 and err == ""
    payload = json.loads(out)
    assert payload["motor_corner_hz"] == pytest.approx(1724, abs=0.5)
    rows = payload["rows"]
    assert [r["filter"] for r in rows][0] == "no filter"
    assert rows[1]["LC corner (Hz)"] == pytest.approx(6786, abs=0.5)
    assert rows[0]["ripple (mA RMS)"] > 100 * rows[1]["ripple (mA RMS)"]
    assert rows[0]["Table 2 ripple (mA RMS)"] == pytest.approx(1030)


def test_pwm_json_rms_values(run):
    status, out, _ = run("drive", "pwm", "--duty", "-0.25", "0", "0.64", "--supply-v", "20", "--json")
    assert status == 0
    rows = json.loads(out)["rows"]
    assert [r["RMS anti-phase (V)"] for r in rows] == pytest.approx([20, 20, 20])
    assert [r["RMS unipolar (V)"] for r in rows] == pytest.approx([10, 0, 16])
    assert [r["mean (V)"] for r in rows] == pytest.approx([-5, 0, 12.8])


def test_heatsink_table_and_csv(run, tmp_path):
    target = tmp_path / "tests.csv"
    status, out, _ = run("drive", "heatsink", "--csv", str(target))
    assert status == 0
    assert "0.3425" in out and "-0.445" in out and "1.32" in out
    assert target.read_text().splitlines()[0].startswith("test,T_sink (C)")


@pytest.mark.parametrize(
    ("argv", "option", "allowed"),
    [
        (["pwm", "--duty", "1.5"], "--duty", ">= -1 and <= 1"),
        (["pwm", "--duty", "nan"], "--duty", ">= -1 and <= 1"),
        (["filter", "--duty", "-2"], "--duty", ">= -1 and <= 1"),
        (["pwm", "--motor-resistance-ohm", "-1.3"], "--motor-resistance-ohm", "> 0"),
        (["filter", "--motor-inductance-uh", "-120"], "--motor-inductance-uh", "> 0"),
        (["filter", "--inductance-uh", "-10"], "--inductance-uh", "> 0"),
        (["filter", "--capacitance-uf", "nan"], "--capacitance-uf", "> 0"),
        (["filter", "--bridge-resistance-ohm", "-0.1"], "--bridge-resistance-ohm", ">= 0"),
        (["filter", "--supply-v", "inf"], "--supply-v", "> 0"),
        (["heatsink", "--junction-max-c", "30"], "--junction-max-c", "above --ambient-c"),
        (["heatsink", "--case-max-c", "nan"], "--case-max-c", "finite"),
        (["heatsink", "--heat-w", "0"], "--heat-w", "> 0"),
        (["heatsink", "--r-cs-c-per-w", "-0.2"], "--r-cs-c-per-w", ">= 0"),
        (["heatsink", "--test", "bad", "50", "40", "27", "50"], "--test bad", "case >= sink >= ambient"),
        (["heatsink", "--test", "bad", "x", "40", "27", "50"], "--test bad T_SINK_C", "must be a number"),
    ],
)
def test_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, option, allowed):
    target = tmp_path / "out.csv"
    err = refused(["drive", *argv, "--csv", target], [allowed], target)
    assert err.startswith(f"rhex: error: {option}")                    # the message starts with the option


def test_a_csv_path_that_is_a_folder_exits_2(refused, tmp_path):
    err = refused(["drive", "pwm", "--csv", tmp_path], ["folder"])
    assert err.startswith("rhex: error: --csv")
    assert list(tmp_path.iterdir()) == []
