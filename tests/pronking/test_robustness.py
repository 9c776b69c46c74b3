"""rhex robustness: the cases the issue lists, each case's row, and the open-loop gait's known limits."""

import json
import math

import pytest

from rhex.cli.main import main
from rhex.control.closed_loop import ClosedLoopSettings
from rhex.control.pronk import TABLE7_BACK
from rhex.experiments.robustness import CASES, controller
from rhex.params import load_params


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness")
    import contextlib
    import io

    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert main(["robustness", "--runs", "1", "--duration", "12.5", "--json", "--out", str(out)]) == 0
    return json.loads(text.getvalue()), out


def test_every_case_has_its_row_and_the_commanded_ones_are_skipped_for_the_open_loop(result):
    record, out = result
    names = [c["name"] for c in record["cases"]]
    assert names + record["skipped_cases"] == [case.name for case in CASES if not case.commanded] + \
        [case.name for case in CASES if case.commanded]
    assert record["skipped_cases"] == ["speed 0.4 m/s", "speed 0.8 m/s", "speed 1.2 m/s", "3D 90 deg turn at 20 deg/s"]
    for row in record["cases"]:
        assert {"name", "controller", "runs", "successes", "speed_mps", "specific_resistance",
                "mean_hops_to_failure"} <= set(row) and row["controller"] == "table7" and row["runs"] == 1
        assert (row["speed_mps"] is None) == (row["successes"] == 0)
        assert (row["mean_hops_to_failure"] is None) == (row["successes"] == row["runs"])
    assert (out / "robustness.png").exists() and (out / "robustness.json").exists()


def test_the_open_loop_gait_pronks_on_linoleum_and_not_on_the_radial_legs(result):
    """§4.6's 25 of 25 on linoleum (README: Speed trials), and 0 of 25 on Table 9's radial legs as read."""
    rows = {c["name"]: c for c in result[0]["cases"]}
    linoleum = rows["linoleum, four-bar legs"]
    assert linoleum["successes"] == 1 and 0.8 < linoleum["speed_mps"] < 1.2
    assert rows["radial legs"]["successes"] == 0 and rows["radial legs"]["mean_hops_to_failure"] < 20


def test_an_unknown_controller_and_a_terrain_are_refused(capsys):
    assert main(["robustness", "--controller", "raibert", "--runs", "1"]) == 2
    assert "invalid choice: 'raibert'" in capsys.readouterr().err
    assert main(["robustness", "--terrain", "rough:1", "--runs", "1"]) == 2
    assert "each robustness case sets its own ground" in capsys.readouterr().err


def test_cases_runs_only_the_named_cases_and_an_unknown_key_is_refused(tmp_path, capsys):
    assert main(["robustness", "--cases", "tile,speed0.4", "--runs", "1", "--duration", "12.5", "--json",
                 "--out", str(tmp_path / "two")]) == 0
    record = json.loads(capsys.readouterr().out)
    assert [c["key"] for c in record["cases"]] == ["tile"] and record["skipped_cases"] == ["speed 0.4 m/s"]
    assert record["settings"]["cases"] == ["tile", "speed0.4"]
    assert main(["robustness", "--cases", "lino", "--runs", "1", "--out", str(tmp_path / "bad")]) == 2
    assert "choose one of: linoleum, tile, carpet" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    assert main(["robustness", "--cases", "speed0.4,3d-turn", "--runs", "1", "--out", str(tmp_path / "none")]) == 2
    assert "names only cases that command a speed or a turn" in capsys.readouterr().err
    assert not (tmp_path / "none").exists()


def test_a_commanded_speed_applies_to_the_closed_loops_uncommanded_cases(tmp_path, capsys):
    """--speed 0.5: carpet, where the 1 m/s gait stubs (README), is run commanded and judged on 0.5 m/s, and
    pronks it; the speed case keeps its own 0.4. The open loop takes no command."""
    assert main(["robustness", "--controller", "closed-loop", "--speed", "0.5", "--cases", "carpet,speed0.4",
                 "--runs", "1", "--duration", "12.5", "--json", "--out", str(tmp_path / "slow")]) == 0
    record = json.loads(capsys.readouterr().out)
    carpet, slow = record["cases"]
    assert carpet["command"]["speed_mps"] == 0.5 and slow["command"]["speed_mps"] == 0.4
    assert carpet["successes"] == 1 and carpet["speed_mps"] == pytest.approx(0.5, rel=0.05)
    assert record["settings"]["speed_mps"] == 0.5
    assert main(["robustness", "--speed", "0.5", "--runs", "1", "--out", str(tmp_path / "open")]) == 2
    assert "--speed commands the closed loop" in capsys.readouterr().err and not (tmp_path / "open").exists()


def test_the_closed_loops_rows_count_the_runs_that_sensed_a_slippery_or_a_grippy_floor(tmp_path, capsys):
    """Tile's launch lands unseen, carpet's early, linoleum's between (README: Robustness): the closed loop's rows
    say so, and on carpet it pronks at the grippy speed; the open loop's rows have no such count."""
    assert main(["robustness", "--controller", "both", "--cases", "tile,carpet,linoleum", "--runs", "1", "--duration",
                 "12.5", "--json", "--out", str(tmp_path / "floors")]) == 0
    rows = {(c["key"], c["controller"]): c for c in json.loads(capsys.readouterr().out)["cases"]}
    sensed = {key: (rows[key, "closed-loop"]["slippery_floor_runs"], rows[key, "closed-loop"]["grippy_floor_runs"])
              for key in ("tile", "carpet", "linoleum")}
    assert sensed == {"tile": (1, 0), "carpet": (0, 1), "linoleum": (0, 0)}
    assert rows["carpet", "closed-loop"]["speed_mps"] == pytest.approx(0.5, rel=0.05)
    assert "slippery_floor_runs" not in rows["tile", "table7"]


def test_a_settings_files_closed_loop_gains_reach_every_case_under_its_commands(tmp_path, capsys):
    """The closed loop's gains come from a settings file's [closed_loop]; the cases keep their commands. Its
    commands there, and its gains with the open loop, are refused with nothing written."""
    trimmed = ClosedLoopSettings(back_touchdown_offset=math.radians(-2.0), speed_kp=0.1)
    turn = next(case for case in CASES if case.key == "3d-turn")
    pronk = controller(load_params(legs="four-bar"), turn, 1.2, True, trimmed)
    assert pronk.back.touchdown_angle == pytest.approx(TABLE7_BACK.touchdown_angle + math.radians(-2.0))
    assert pronk.settings.speed_kp == 0.1 and pronk.settings.yaw_rate == turn.yaw_rate
    assert pronk.settings.turn_angle == turn.turn and pronk.settings.speed == 1.0
    good = tmp_path / "gains.toml"
    good.write_text('controller = "closed-loop"\n[closed_loop]\nspeed_kp = 0.1\n')
    assert main(["robustness", "--settings", str(good), "--cases", "linoleum", "--runs", "1", "--duration", "12.5",
                 "--json", "--out", str(tmp_path / "gains")]) == 0
    assert json.loads(capsys.readouterr().out)["settings"]["closed_loop"] == {"speed_kp": 0.1}
    for text, why in (('controller = "closed-loop"\n[closed_loop]\nspeed = 0.7\n', "closed_loop.speed is a command"),
                      ("[closed_loop]\nspeed_kp = 0.1\n", "closed_loop settings are the closed loop's")):
        bad = tmp_path / "bad.toml"
        bad.write_text(text)
        assert main(["robustness", "--settings", str(bad), "--runs", "1", "--out", str(tmp_path / "bad")]) == 2
        assert why in capsys.readouterr().err and not (tmp_path / "bad").exists()
