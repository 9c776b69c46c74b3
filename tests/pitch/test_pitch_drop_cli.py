"""``rhex pitch-drop``: outputs written; bad input refused with one message, exit 2 and nothing written."""

import csv
import json

import pytest

from rhex.simulation.log_file import read_log_table


def test_kinematic_json_csv_and_figures(run, tmp_path):
    out = tmp_path / "k"
    status, stdout, _ = run("pitch-drop", "--method", "kinematic", "--moments=-100,0,100", "--touchdown-angle", 10,
                            "--json", "--out", out)
    assert status == 0
    result = json.loads(stdout)
    assert [r["moment_nm"] for r in result["trials"]] == [-100, 0, 100]
    assert [r["moment_thesis_sign_nm"] for r in result["trials"]] == [100, 0, -100]
    assert result["reaction_factor"]["used"] == pytest.approx(0.360, abs=1e-3)
    rows = list(csv.DictReader((out / "pitch_drop.csv").open()))
    assert len(rows) == 3 and {"pitch_liftoff_deg", "pitch_rate_liftoff_dps", "peak_pitch_rate_dps"} <= set(rows[0])
    record = json.loads((out / "pitch_drop.json").read_text())
    assert record["run"]["params"]["body"]["pitch_inertia"] == 0.171
    for name in ("moment_-100Nm", "moment_+0Nm", "moment_+100Nm"):
        assert (out / f"{name}.png").stat().st_size > 10_000
        assert list(read_log_table(out / f"timeseries_{name}.parquet"))[0] == "time_s"
    assert (out / "pitch_drop_all.png").stat().st_size > 10_000


def test_plane_table_says_what_section_5_5_finds(run, tmp_path):
    status, text, _ = run("pitch-drop", "--method", "plane", "--planes=-1,0,1", "--middle-angle", 15, "--out", tmp_path)
    assert status == 0
    assert "touchdown_front_ms" in text and "§5.5 reports" in text and "controls pitch at liftoff" in text


@pytest.mark.parametrize("argv, words", [
    (["--method", "plane", "--planes=-2,0,2", "--middle-angle", "15"],
     ["-2 deg is unreachable", "reachable at this middle angle: -1.09 to +1.54 deg"]),
    (["--moments=0,150"], ["saturates every motor", "6.3 N*m", "|N| <= 105.4 N*m"]),
    (["--moments=0,50", "--touchdown-angle", "1"], ["--touchdown-angle = 1 deg", ">= 3 and <= 30 deg"]),
    (["--moments=1,x"], ["--moments", "must be a number", "'x'"]),
    (["--moments=1,1"], ["repeats"]),
    (["--method", "plane", "--moments=1"], ["--moments applies to --method kinematic"]),
    (["--height", "0"], ["--height"]),
    (["--set", "body.mass=0"], ["body.mass"]),
])
def test_bad_input_exits_2_with_one_message_and_writes_nothing(refused, tmp_path, argv, words):
    out = tmp_path / "never"
    refused(["pitch-drop", *argv, "--out", out], words, out)
