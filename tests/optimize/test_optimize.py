"""rhex optimize: the search space from the settings' metadata, a study that survives kill -9, the same trials on
a process pool and on Ray, and best settings that the run commands take."""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from rhex.cli.main import main
from rhex.experiments.optimize import (HELD_OUT, Optimization, OptimizeSettings, baseline, evaluate, optimize,
                                       robustness_objective, search_space, trial_settings)
from rhex.experiments.pronk import PronkSettings
from rhex.experiments.speed_trials import SpeedTrialSettings, speed_trials
from rhex.params import load_params

PARAMS = load_params(legs="four-bar")


def _trials(study: Path, name: str = "efficiency-table7") -> list:
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    return optuna.load_study(study_name=name, storage=JournalStorage(JournalFileBackend(str(study)))).trials


def _complete(study: Path) -> list:
    return [t for t in _trials(study) if t.state.name == "COMPLETE"]


def test_the_search_space_is_the_settings_own_and_inside_their_allowed_ranges():
    knobs = {k.name: k for k in search_space("closed-loop")}
    table7 = {f"gait.{g}.{f}" for g in ("front", "back")
              for f in ("touchdown_angle", "speed_1", "speed_2", "split", "sweep_time")}
    gains = {f"gains.{f}" for f in ("stance_kp", "stance_kd", "flight_kp", "flight_kd")}
    loop = {f"closed_loop.{f}" for f in ("speed_kp", "speed_ki", "speed_filter")}
    assert set(knobs) == table7 | gains | loop and set(k.name for k in search_space("table7")) == table7 | gains
    defaults = baseline("closed-loop")
    for name, knob in knobs.items():
        assert knob.low < defaults[name] < knob.high, name       # Table 7 and the chosen gains lie inside
        for value in (knob.low, knob.high):                      # and the range is allowed by the field itself
            trial_settings("closed-loop", {**defaults, name: value}, 1).validate()
    assert knobs["gait.front.speed_1"].high < PARAMS.motor.max_hip_speed     # the rated hip speed (Table 9)


def test_a_study_killed_mid_trial_resumes_without_losing_or_repeating_a_trial(tmp_path):
    """kill -9 while a trial runs, then the same command again: the finished trials stay as they were, the one
    killed is asked again, and the study ends as an uninterrupted one with the same seed does."""
    study, out = tmp_path / "killed.journal", tmp_path / "out"
    command = [sys.executable, "-m", "rhex", "optimize", "--budget", "5", "--seeds", "1", "--workers", "1",
               "--study", str(study), "--out", str(out), "--json"]
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if study.exists() and len(_complete(study)) >= 2 and any(t.state.name == "RUNNING" for t in _trials(study)):
            break
        time.sleep(0.05)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    before = {t.number: (t.params, t.value) for t in _complete(study)}
    assert 2 <= len(before) < 5
    assert subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0
    after = _complete(study)
    assert len(after) == 5
    assert all(before[t.number] == (t.params, t.value) for t in after if t.number in before)
    killed = [t for t in _trials(study) if t.state.name == "FAIL"]        # all its parameters, or those proposed
    assert len(killed) == 1 and any(all(t.params[k] == v for k, v in killed[0].params.items()) for t in after)
    whole = tmp_path / "whole.journal"
    optimize(PARAMS, OptimizeSettings(budget=5, seeds=1, study=whole), seed=0)
    assert [(t.params, t.value) for t in after] == [(t.params, t.value) for t in _complete(whole)]


def test_ray_and_the_process_pool_run_the_same_trials(tmp_path):
    pytest.importorskip("ray")
    import ray

    pool = optimize(PARAMS, OptimizeSettings(budget=4, seeds=1, study=tmp_path / "pool.journal"), seed=3, workers=2)
    try:
        on_ray = optimize(PARAMS, OptimizeSettings(budget=4, seeds=1, study=tmp_path / "ray.journal", ray="local"),
                          seed=3, workers=2)
    finally:
        ray.shutdown()
    assert "Ray" in on_ray.where and "pool" in pool.where
    assert [(t["params"], t["objective"]) for t in on_ray.trials] == [(t["params"], t["objective"]) for t in pool.trials]
    assert len({str(t["params"]) for t in pool.trials}) == 4           # four different trials


def test_a_cmaes_study_runs_and_proposes_the_same_trials_for_the_same_seed(tmp_path):
    studies = [optimize(PARAMS, OptimizeSettings(budget=3, seeds=1, sampler="cmaes", study=tmp_path / f"{i}.journal"),
                        seed=5) for i in range(2)]
    first, second = ([(t["params"], t["objective"]) for t in s.trials] for s in studies)
    assert first == second and len({str(params) for params, _ in first}) == 3


def test_the_best_settings_file_is_taken_by_pronk_and_the_speed_trials(tmp_path):
    values = {**baseline("table7"), "gait.front.touchdown_angle": math.radians(20), "gains.stance_kp": 4.5}
    trial = {"number": 0, "state": "complete", "objective": 1.5, "params": values, "feasible": True,
             "successes": 1, "runs": 1, "speed_mps": 1.02, "specific_resistance": 1.5}
    result = Optimization([trial], search_space("table7"), OptimizeSettings(), 0, "this process")
    path = tmp_path / "best.toml"
    path.write_text(tomli_w.dumps(result.best_settings()))
    for settings_class in (PronkSettings, SpeedTrialSettings):
        settings = settings_class.from_toml(path)
        assert settings.gait.front.touchdown_angle == math.radians(20) and settings.gains.stance_kp == 4.5
        assert dataclasses.replace(settings.gait.back) == SpeedTrialSettings().gait.back


def test_the_robustness_objective_orders_by_the_worst_case_then_by_the_mean():
    """Over every table of three cases of four runs each: a better worst case always scores better, and equal worst
    cases are ordered by their mean rate."""
    runs = 4
    tables = [np.array(t) / runs for t in np.ndindex(runs + 1, runs + 1, runs + 1)]
    score = {tuple(t): robustness_objective(list(t), runs) for t in tables}
    for a in tables:
        for b in tables:
            key_a, key_b = (a.min(), a.mean()), (b.min(), b.mean())
            if key_a > key_b:
                assert score[tuple(a)] < score[tuple(b)], (a, b)
            elif key_a == key_b:
                assert score[tuple(a)] == score[tuple(b)]


def test_the_trial_table_holds_every_searched_parameter(tmp_path):
    values = {**baseline("closed-loop"), "gait.back.split": 0.4}
    trial = {"number": 0, "state": "complete", "objective": -0.3, "params": values, "feasible": True,
             "successes": 1, "runs": 4, "speed_mps": None, "specific_resistance": None, "worst_case_rate": 0.25,
             "mean_case_rate": 0.5, "robustness_cases": {"tile": 0.25, "carpet": 0.75}}
    settings = OptimizeSettings(objective="robustness", controller="closed-loop")
    result = Optimization([trial], search_space("closed-loop"), settings, 0, "this process")
    result.write(tmp_path)
    import csv
    with open(tmp_path / "optimize.csv") as f:
        (row,) = csv.DictReader(f)
    assert {f"param {k}" for k in values} <= set(row) and float(row["param gait.back.split"]) == 0.4
    assert float(row["worst_case_rate"]) == 0.25 and float(row["mean_case_rate"]) == 0.5
    assert "no seed timed" in result.report() and "carpet 0.75" in result.report()


def test_bad_studies_are_refused(tmp_path, capsys):
    assert main(["optimize", "--study", str(tmp_path / "study.db"), "--budget", "1"]) == 2
    assert "journal" in capsys.readouterr().err
    assert main(["optimize", "--budget", "0", "--study", str(tmp_path / "a.journal")]) == 2
    assert "--budget" in capsys.readouterr().err
    study = tmp_path / "b.journal"
    optimize(PARAMS, OptimizeSettings(budget=1, seeds=1, study=study), seed=0)
    assert main(["optimize", "--budget", "2", "--seeds", "2", "--study", str(study), "--out", str(tmp_path / "o")]) == 2
    assert "seeds = 1, not 2" in capsys.readouterr().err and not (tmp_path / "o").exists()
    garbage = tmp_path / "c.journal"
    garbage.write_text("garbage")                  # Optuna would append to it, then fail reading it back
    assert main(["optimize", "--budget", "1", "--study", str(garbage), "--out", str(tmp_path / "o")]) == 2
    assert "not an Optuna journal" in capsys.readouterr().err and garbage.read_text() == "garbage"
    (tmp_path / "afile").write_text("")
    assert main(["optimize", "--budget", "1", "--study", str(tmp_path / "afile" / "d.journal")]) == 2
    assert "--study" in capsys.readouterr().err
    assert main(["optimize", "--budget", "1", "--ray", "127.0.0.1:1", "--study", str(tmp_path / "e.journal")]) == 2
    assert "--ray 127.0.0.1:1" in capsys.readouterr().err and not (tmp_path / "e.journal").exists()


def test_a_search_about_a_settings_file_starts_there_and_keeps_to_its_span(tmp_path, capsys):
    centre = {**baseline("table7"), "gait.front.touchdown_angle": math.radians(17.0), "gains.stance_kp": 5.0}
    around = tmp_path / "around.toml"
    trial = {"number": 0, "state": "complete", "objective": 1.5, "params": centre, "feasible": True}
    around.write_text(tomli_w.dumps(Optimization([trial], search_space("table7"), OptimizeSettings(), 0,
                                                 "this process").best_settings()))
    settings = OptimizeSettings(budget=3, seeds=1, sampler="cmaes", study=tmp_path / "local.journal", around=around,
                                span=0.1)
    result = optimize(PARAMS, settings, seed=2)
    assert result.trials[0]["params"] == centre                           # the file's values are the first trial
    declared = {k.name: k for k in search_space("table7")}
    for t in result.trials[1:]:
        for name, value in t["params"].items():
            width = declared[name].high - declared[name].low
            assert abs(value - centre[name]) <= 0.05 * width + 1e-12, name
    assert main(["optimize", "--budget", "4", "--seeds", "1", "--sampler", "cmaes", "--study", str(settings.study),
                 "--around", str(around), "--span", "0.2", "--out", str(tmp_path / "o")]) == 2
    assert "other ranges" in capsys.readouterr().err and not (tmp_path / "o").exists()
    far = tmp_path / "far.toml"
    far.write_text('controller = "table7"\n[gait.front]\ntouchdown_angle = 0.6\n')      # 34 deg: beyond 28
    assert main(["optimize", "--budget", "1", "--around", str(far), "--study", str(tmp_path / "f.journal")]) == 2
    assert "outside its searched range" in capsys.readouterr().err
    assert main(["optimize", "--budget", "1", "--around", str(around), "--controller", "closed-loop",
                 "--study", str(tmp_path / "c.journal")]) == 2
    assert "table7 pronk" in capsys.readouterr().err


def test_a_trial_is_judged_on_runs_that_the_speed_trials_default_seed_does_not_repeat():
    """A study's best is verified by `rhex speed-trials --settings best.toml` (seed 0): on other runs than its own."""
    values = baseline("table7")
    trial = evaluate(PARAMS, "speed", "table7", values, 2, 0)
    settings = trial_settings("table7", values, 2)
    own, verifying = (speed_trials(PARAMS, settings, seed=s).statistics for s in (HELD_OUT, 0))
    assert trial["speed_mps"] == own["speed_mps"]["mean"] != verifying["speed_mps"]["mean"]


@pytest.mark.parametrize("name", ["efficient", "fast", "efficient-start"])
def test_the_example_gaits_are_settings_the_run_commands_take_inside_the_searched_ranges(name):
    path = Path(__file__).resolve().parents[2] / "examples" / "gaits" / f"{name}.toml"
    for settings_class in (PronkSettings, SpeedTrialSettings):
        settings_class.from_toml(path).validate()
    OptimizeSettings(around=path, span=0.15).validate()         # a centre inside every declared range


def _state(pid: int) -> str:
    """A process's state letter from /proc (Z: a zombie, X: dead), or "" once it is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return ""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the kernel's parent-death signal is Linux's")
def test_the_pool_workers_end_with_a_killed_command(tmp_path):
    """kill -9 of rhex optimize --workers 2 mid-trial: its pool workers end with it within 5 s, not after their
    trials (a robustness trial of one seed runs eleven 15 s cases)."""
    study = tmp_path / "pool.journal"
    child = subprocess.Popen([sys.executable, "-m", "rhex", "optimize", "--objective", "robustness", "--budget", "4",
                              "--seeds", "1", "--workers", "2", "--study", str(study), "--out", str(tmp_path / "out")],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, workers = time.monotonic() + 120, []
    while time.monotonic() < deadline and len(workers) < 2:
        try:
            running = study.exists() and any(t.state.name == "RUNNING" for t in _trials(study, "robustness-table7"))
        except KeyError:                                     # the journal read mid-write
            running = False
        if running:
            children = [c for task in Path(f"/proc/{child.pid}/task").iterdir()
                        for c in (task / "children").read_text().split()]
            workers = [int(c) for c in children if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]
        time.sleep(0.05)
    assert len(workers) == 2
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(_state(w) not in ("", "Z", "X") for w in workers):
        time.sleep(0.05)
    assert all(_state(w) in ("", "Z", "X") for w in workers)
