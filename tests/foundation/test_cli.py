"""The command line: outputs written, bad input refused with one message, exit 2 and nothing written."""

import json

import pytest

from rhex.simulation.log_file import read_log_table


def test_params_show_json(run):
    status, stdout, _ = run("params", "show", "--json", "--set", "leg.stiffness=2000")
    assert status == 0
    data = json.loads(stdout)
    assert data["leg"]["stiffness"] == 2000.0 and data["body"]["mass"] == 7.6


def test_simulate_writes_log_record_and_figures(run, tmp_path):
    out = tmp_path / "run"
    status, stdout, _ = run("simulate", "--model", "3d", "--duration", 0.3, "--out", out, "--json", "--seed", 4)
    assert status == 0
    summary = json.loads(stdout)
    assert summary["complete"] is True
    record = json.loads((out / "run.json").read_text())
    assert record["seed"] == 4 and record["complete"] and record["params"]["leg"]["stiffness"] == 1879.0
    assert {"mujoco", "numpy", "python", "rhex"} <= set(record["versions"]) and record["git_revision"]
    log = read_log_table(out / "timeseries.parquet")
    assert {"time_s", "leg1_current_a", "bus_voltage_v", "power_w", "left_front_contact"} <= set(log)
    assert len(log["time_s"]) == 30             # 300 steps, every 10th kept (--log-every's default)
    assert all((out / f).stat().st_size > 1000 for f in ("body_motion.png", "leg_angles.png", "electrical.png"))


def test_diverging_simulation_exits_nonzero_and_marks_the_log(run, tmp_path, monkeypatch):
    """A run the parameter checks let through that diverges anyway (here: with the spring's check off)."""
    monkeypatch.setattr("rhex.params.RobotParams.check_integrable", lambda self: None)
    out = tmp_path / "run"
    status, _, err = run("simulate", "--duration", 1, "--out", out, "--set", "leg.stiffness=1e9")
    assert status == 1
    assert "diverged at t =" in err
    record = json.loads((out / "run.json").read_text())
    assert record["complete"] is False and record["failure"]["time_s"] < 1.0


def test_speed_trials_whose_runs_diverged_exit_1_and_say_when(run, tmp_path, monkeypatch):
    monkeypatch.setattr("rhex.params.RobotParams.check_integrable", lambda self: None)
    status, stdout, err = run("speed-trials", "--runs", 1, "--set", "leg.stiffness=1e8", "--json", "--out", tmp_path)
    assert status == 1 and "1 of 1 runs' simulations diverged" in err
    failure = json.loads(stdout)["trials"][0]["failure"]
    assert failure.startswith("diverged (energy blow-up") and failure.endswith("at t = 0.001 s")


def test_a_diverged_drop_says_which_it_was_and_leaves_no_folder(run, tmp_path, monkeypatch):
    monkeypatch.setattr("rhex.params.RobotParams.check_integrable", lambda self: None)
    status, _, err = run("drop-test", "--drops", 2, "--set", "leg.stiffness=1e8", "--out", tmp_path / "o")
    assert status == 1 and "diverged at t =" in err and "(drop 1 of 2, from " in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--set", "body.mass=-1"], ["body.mass", "> 0 kg"]),
    (["simulate", "--set", "leg.stiffness=nan"], ["leg.stiffness", "finite"]),
    (["simulate", "--set", "leg.stiffness=1e9"], ["leg.stiffness", "sim.timestep", "8e+04 N/m"]),
    (["simulate", "--set", "sim.timestep=1e-9"], ["sim.timestep", ">= 1e-05"]),
    (["simulate", "--set", "leg.springiness=3"], ["leg.springiness"]),
    (["simulate", "--set", "leg.stiffness=stiff"], ["must be a number"]),
    (["simulate", "--duration", "0"], ["--duration", "> 0"]),
    (["simulate", "--leg-angle", "95"], ["--leg-angle"]),
    (["drop-test", "--drops", "0"], ["--drops"]),
    (["drop-test", "--height", "-3"], ["--height"]),
    (["simulate", "--params", "."], ["parameter file", "cannot be read"]),
    (["pronk", "--duration", "1", "--stop", "50"], ["--stop", "up to --duration"]),
    (["pronk", "--stop", "inf"], ["--stop"]),
    (["pronk", "--duration", "0.3"], ["--duration", "too short"]),
    (["pronk", "--duration", "3", "--stop", "0.5"], ["--stop", "too short"]),
    (["drop-test", "--controller", "pronk", "--leg-angle", "25"], ["--leg-angle", "--controller hold"]),
    (["energetics", "--duration", "1"], ["--duration", "> 1.5 and <= 600 s"]),
    (["energetics", "--duration", "3", "--settle", "2.5"], ["--settle"]),
    (["return-map", "--legs", "springy"], ["--legs", "invalid choice"]),
    (["pronk", "--duration", "ten"], ["--duration", "'ten' is not a number"]),
    (["walk", "--period", "0"], ["--period = 0 s", "> 0 s"]),
    (["pitch-drop", "--touchdown-angle", "nan"], ["--touchdown-angle", ">= 3 and <= 30 deg"]),
    (["drop-test", "--terrain", "rough:1"], ["--terrain", "allowed: flat"]),
    (["surfaces", "--set", "ground.surface=tile"], ["ground.surface", "each floor sets its own"]),
    (["simulate", "--duration", "0.2", "--push=5@random"], ["--push", "random time", "longer than 0.5 s"]),
    (["simulate", "--push=5@0.5:"], ["--push", "is not a push"]),
])
def test_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, words):
    out = tmp_path / "never"
    refused([*argv, "--out", out], words, out)


def test_a_terrain_the_command_would_not_use_is_refused(refused):
    refused(["slip", "--terrain", "slope:10"], ["--terrain", "level floor", "allowed: flat"])


def test_drop_test_json(run, tmp_path):
    status, stdout, _ = run("drop-test", "--drops", 2, "--json", "--out", tmp_path)
    assert status == 0
    result = json.loads(stdout)
    s = result["stance_time_ms"]
    assert set(s) == {"mean", "std", "per_drop"} and len(s["per_drop"]) == 2
    assert (tmp_path / "drop_test.csv").exists()
