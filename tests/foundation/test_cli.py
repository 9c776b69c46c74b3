"""The command line: outputs written, bad input refused with one message, exit 2 and nothing written."""

import json

import pytest

from rhex.cli.main import main


def test_params_show_json(capsys):
    assert main(["params", "show", "--json", "--set", "leg.stiffness=2000"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["leg"]["stiffness"] == 2000.0 and data["body"]["mass"] == 7.6


def test_simulate_writes_log_record_and_figures(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--model", "3d", "--duration", "0.3", "--out", str(out), "--json", "--seed", "4"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["complete"] is True
    record = json.loads((out / "run.json").read_text())
    assert record["seed"] == 4 and record["complete"] and record["params"]["leg"]["stiffness"] == 1879.0
    assert {"mujoco", "numpy", "python", "rhex"} <= set(record["versions"]) and record["git_revision"]
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert {"time_s", "leg1_current_a", "bus_voltage_v", "power_w", "left_front_contact"} <= set(header)
    assert len((out / "timeseries.csv").read_text().splitlines()) == 301
    assert all((out / f).stat().st_size > 1000 for f in ("body_motion.png", "leg_angles.png", "electrical.png"))


def test_diverging_simulation_exits_nonzero_and_marks_the_log(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", "--duration", "1", "--out", str(out), "--set", "leg.stiffness=1e9"])
    assert code == 1
    assert "diverged at t =" in capsys.readouterr().err
    record = json.loads((out / "run.json").read_text())
    assert record["complete"] is False and record["failure"]["time_s"] < 1.0


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--set", "body.mass=-1"], ["body.mass", "> 0 kg"]),
    (["simulate", "--set", "leg.stiffness=nan"], ["leg.stiffness", "finite"]),
    (["simulate", "--set", "leg.springiness=3"], ["leg.springiness"]),
    (["simulate", "--set", "leg.stiffness=stiff"], ["must be a number"]),
    (["simulate", "--duration", "0"], ["--duration", "> 0"]),
    (["simulate", "--leg-angle", "95"], ["--leg-angle"]),
    (["drop-test", "--drops", "0"], ["--drops"]),
    (["drop-test", "--height", "-3"], ["--height"]),
    (["simulate", "--params", "."], ["parameter file", "cannot be read"]),
    (["pronk", "--duration", "1", "--stop", "50"], ["--stop", "up to --duration"]),
    (["pronk", "--stop", "inf"], ["--stop"]),
])
def test_bad_input_exits_2_with_one_message_and_writes_nothing(tmp_path, capsys, argv, words):
    out = tmp_path / "never"
    assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rhex: error:") and len(err.splitlines()) == 1
    assert all(w in err for w in words)
    assert not out.exists()


def test_drop_test_json(tmp_path, capsys):
    assert main(["drop-test", "--drops", "2", "--json", "--out", str(tmp_path)]) == 0
    result = json.loads(capsys.readouterr().out)
    s = result["stance_time_ms"]
    assert set(s) == {"mean", "std", "per_drop"} and len(s["per_drop"]) == 2
    assert (tmp_path / "drop_test.csv").exists()
