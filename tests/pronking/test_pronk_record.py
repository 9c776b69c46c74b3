"""A pronking run records everything that ran, and its record reproduces it."""

from __future__ import annotations

import json
import math

import pytest

from rhex.cli.main import main
from rhex.experiments import rerun
from rhex.jsonable import to_jsonable


def test_run_json_records_params_controller_settings_and_seed_and_reruns_identically(tmp_path, capsys):
    out = tmp_path / "pronk"
    argv = ["pronk", "--duration", "3.8", "--gait", "front.touchdown_angle=17", "--set", "leg.stiffness=1900",
            "--seed", "3", "--out", str(out), "--json"]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    record = json.loads((out / "run.json").read_text())
    assert record["experiment"] == "pronk" and record["seed"] == 3 and record["legs"] == "four-bar"
    assert record["params"]["leg"]["stiffness"] == 1900 and record["params"]["leg"]["compliance_angle"] == 0.6
    settings = record["settings"]
    assert settings["gait"]["front"]["touchdown_angle"] == pytest.approx(math.radians(17))   # SI in the record
    assert settings["gait"]["back"]["touchdown_angle"] == pytest.approx(math.radians(15))    # Table 7
    assert settings["gains"]["stance_kp"] == 4.0 and settings["touchdown"]["high_current"] == 2.0
    assert set(record["versions"]) >= {"python", "rhex", "mujoco", "numpy"} and record["git_revision"]
    assert record["summary"] == printed
    again = rerun(out / "run.json")
    assert to_jsonable(again.summary) == record["summary"]
