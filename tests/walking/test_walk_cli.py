"""``rhex walk`` and ``rhex walk-sweep`` through the real entry point: their outputs, and bad input refused."""

import csv
import json

import pytest

from rhex.experiments import contract
from rhex.jsonable import dumps_json
from rhex.simulation.log_file import read_log_table


def test_walk_writes_the_run_and_prints_the_figures_of_merit(run, tmp_path):
    out = tmp_path / "walk"
    status, stdout, _ = run("walk", "--duration", 2.3, "--offset", 0, "--out", out, "--json", "--seed", 3)
    assert status == 0
    summary = json.loads(stdout)
    assert summary["cycles"] == 1 and summary["speed_mps"] > 0.2 and summary["power_w"] > 0
    assert len(summary["duty_factor"]["measured"]) == 6 and summary["specific_resistance"] > 0
    record = json.loads((out / "run.json").read_text())
    assert record["complete"] and record["seed"] == 3 and record["model"] == "3d" and record["experiment"] == "walk"
    assert record["settings"]["period"] == 0.53 and record["settings"]["offset"] == 0.0
    assert record["experiment"] == "walk" and record["settings"]["offset"] == 0.0
    assert record["settings"]["gains"] == {"kp": 4.0, "kd": 0.06}
    assert len(read_log_table(out / "timeseries.parquet")["time_s"]) == 230     # 2300 steps, every 10th kept
    for name in ("leg_angles.png", "leg1_trajectory.png", "body_motion.png", "horizontal_motion.png", "electrical.png"):
        assert (out / name).stat().st_size > 1000
    status, stdout, _ = run("walk", "--duration", 2.3, "--out", out)
    assert status == 0 and "specific resistance" in stdout and "duty factor legs 1-6" in stdout


def test_walk_sweep_table_csv_json_and_speed_map(run, tmp_path):
    out = tmp_path / "sweep"
    status, stdout, _ = run("walk-sweep", "--periods", "0.3,0.45", "--sweeps", "40", "--duty", 0.55,
                            "--duration", 2.5, "--out", out, "--json")
    assert status == 0
    result = json.loads(stdout)
    fast, slow = result["rows"]
    assert not fast["feasible"] and "above the rated 31.76 rad/s" in fast["note"]      # 41 rad/s recirculation
    assert slow["feasible"] and slow["speed_mps"] > 0.3
    assert result["thesis"]["speed_mps"] == 0.7
    # the 0.45 s walk is the only feasible one, and statically stable (support margin measured 50 mm): the fastest
    assert slow["statically_stable"]
    best = result["fastest_statically_stable"]
    assert best is not None and {k: best[k] for k in slow} == slow
    # its legs hardly slip: measured 0.389 m/s against 0.387 m/s for rigid legs rolling over the 40 deg chord
    assert slow["speed_mps"] == pytest.approx(slow["kinematic_speed_mps"], rel=0.1)
    rows = list(csv.DictReader((out / "walk_sweep.csv").open()))
    assert [r["period_s"] for r in rows] == ["0.3", "0.45"]
    written = json.loads((out / "walk_sweep.json").read_text())
    assert written["settings"]["duty"] == 0.55 and written["run"]["settings"]["duty"] == 0.55
    assert (out / "walk_sweep_speed.png").stat().st_size > 1000
    # the JSON file records what ran: running it again gives the same sweep
    again = contract.rerun(out / "walk_sweep.json")
    assert json.loads(dumps_json(again.to_json())) == {k: v for k, v in written.items() if k != "run"}


@pytest.mark.parametrize("argv, words", [
    (["walk", "--duty", "1.2"], ["--duty", "> 0 and < 1"]),
    (["walk", "--duty", "0"], ["--duty", "> 0 and < 1"]),
    (["walk", "--period", "-0.5"], ["--period", "> 0 s"]),
    (["walk", "--sweep", "400"], ["--sweep", "< 180 deg"]),
    (["walk", "--duty", "0.99"], ["--duty", "leaves no sweep", "duty below 0.8134"]),
    (["walk", "--offset", "80"], ["--offset = 80 deg", "|offset| < 70.0009 deg"]),
    (["walk", "--duration", "1"], ["--duration", "too short"]),
    (["walk", "--stop", "0.1"], ["--stop", "after --start"]),
    (["walk-sweep", "--periods", "0.4,x"], ["--periods", "must be a number"]),
    (["walk-sweep", "--sweeps", "0,40"], ["--sweeps", "> 0 and < 180 deg"]),
    (["walk-sweep", "--duty", "1"], ["--duty", "> 0 and < 1"]),
])
def test_bad_gait_parameters_exit_2_with_one_message_and_write_nothing(refused, tmp_path, argv, words):
    out = tmp_path / "never"
    refused([*argv, "--out", out], words, out)


# Gaits the hips cannot turn at their rated speed (motor.max_hip_speed, a robot parameter, Table 9).
BEYOND_RATED_SPEED = [
    (["walk", "--period", "0.1"], ["period", ">= 0.1978 s"]),
    (["walk", "--period", "0.3", "--sweep", "40"], ["sweep", "recirculation", "allowed"]),
    (["walk-sweep", "--periods", "0.2,0.25", "--sweeps", "30"], ["no (period, sweep) pair", "recirculation"]),
]


@pytest.mark.parametrize("argv, words", BEYOND_RATED_SPEED)
def test_gaits_beyond_the_rated_hip_speed_exit_2_with_one_message(refused, tmp_path, argv, words):
    refused([*argv, "--out", tmp_path / "never"], words)


@pytest.mark.parametrize("argv, words", BEYOND_RATED_SPEED)
def test_gaits_beyond_the_rated_hip_speed_write_nothing(refused, tmp_path, argv, words):
    out = tmp_path / "never"
    refused([*argv, "--out", out], words, out)
