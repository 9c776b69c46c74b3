"""``rhex pitch-pronk``: outputs written; bad input refused with one message naming it, exit 2 and nothing written."""

import csv
import json

import pytest


def test_one_short_run_writes_table_csv_json_and_figure(run, tmp_path):
    out = tmp_path / "pp"
    # 3 s from release: the pronk starts at ~1.4 s and cannot cover 4 m, so the run stalls; quick
    status, stdout, _ = run("pitch-pronk", "--runs", 1, "--methods", "none,kinematic", "--timeout", 3, "--json",
                            "--out", out)
    assert status == 0
    result = json.loads(stdout)
    assert [s["method"] for s in result["summary"]] == ["none", "kinematic"]
    assert all(t["failure"].startswith("stall") for t in result["trials"])
    assert result["gains"]["kp_nm_per_rad"] > 0 and result["settings"]["start_delay_s"] == 1.4
    rows = list(csv.DictReader((out / "pitch_pronk.csv").open()))
    assert [r["method"] for r in rows] == ["none", "kinematic"] and "reversal_share" in rows[0]
    assert len(list(csv.DictReader((out / "pitch_pronk_summary.csv").open()))) == 2
    assert json.loads((out / "pitch_pronk.json").read_text())["run"]["params"]["body"]["pitch_inertia"] == 0.171
    assert (out / "pitch_pronk.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv, words", [
    (["--runs", "0"], ["--runs", ">= 1 and <= 1000"]),
    (["--methods", "none,pid"], ["--methods", "unknown 'pid'"]),
    (["--methods", "plane,plane"], ["--methods", "repeats"]),
    (["--timeout", "1"], ["--timeout", ">= 2 and <= 600 s"]),
    (["--gain-scale", "-1"], ["--gain-scale", "> 0"]),
    (["--gain-scale", "nan"], ["--gain-scale = nan"]),
    (["--seed", "-3"], ["--seed", "0 or more"]),
    (["--set", "leg.stiffness=-5"], ["leg.stiffness", "> 0 N/m"]),
])
def test_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, words):
    out = tmp_path / "never"
    refused(["pitch-pronk", *argv, "--out", out], words, out)


def test_out_that_is_a_file_is_refused(refused, tmp_path):
    path = tmp_path / "file"
    path.write_text("keep")
    refused(["pitch-pronk", "--runs", 1, "--out", path], ["--out", "is a file"])
    assert path.read_text() == "keep"
