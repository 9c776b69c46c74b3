"""The run log on disk (issue 14, point 5): Parquet gives back ``log.columns()`` to the bit, CSV to its 9 printed
digits; ``log_every=K`` keeps rows 0, K, 2K, ...; a failed write leaves no file; the commands that write logs
take ``--format`` and ``--log-every``, refuse bad values with one message, and record what they wrote."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import RandomDuty
from rhex.params import load_params
from rhex.simulation import Simulation
from rhex.simulation.log_file import read_log_table, write_log


@pytest.fixture(scope="module")
def logs():
    """A sagittal and a 3D log of random duties, 0.123 s: 123 rows, a count that no K
    tested here but 1 divides."""
    params = load_params(None, [])
    return {model: Simulation(params, model, seed=1).run(RandomDuty(0.5, seed=2), 0.123)
            for model in ("sagittal", "3d")}


def _printed(column: np.ndarray) -> np.ndarray:
    """A column as the CSV prints it (9 significant digits), read back."""
    return np.array([float(f"{v:.9g}") for v in column])


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("model", ["sagittal", "3d"])
def test_parquet_gives_back_the_columns_to_the_bit(logs, model, tmp_path):
    log = logs[model]
    write_log(tmp_path / "log.parquet", log)
    table, columns = read_log_table(tmp_path / "log.parquet"), log.columns()
    assert list(table) == list(columns)
    bad = [name for name in columns if not _same_bits(table[name], np.asarray(columns[name]))]
    assert not bad, bad
    assert table["leg1_state"].dtype == np.int64 and table["time_s"].dtype == np.float64


@pytest.mark.parametrize("model", ["sagittal", "3d"])
def test_csv_gives_back_the_columns_to_its_printed_digits(logs, model, tmp_path):
    log = logs[model]
    write_log(tmp_path / "log.csv", log)
    table, columns = read_log_table(tmp_path / "log.csv"), log.columns()
    assert list(table) == list(columns)
    bad = [name for name in columns if not np.array_equal(table[name], _printed(columns[name]))]
    assert not bad, bad


@pytest.mark.parametrize("every", [1, 2, 7, 200])
@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_log_every_keeps_rows_0_k_2k(logs, every, suffix, tmp_path):
    log = logs["sagittal"]
    write_log(tmp_path / f"log{suffix}", log, log_every=every)
    table, columns = read_log_table(tmp_path / f"log{suffix}"), log.columns()
    assert len(table["time_s"]) == len(range(0, log.n, every))
    for name, column in columns.items():
        kept = column[::every]
        assert (_same_bits(table[name], kept) if suffix == ".parquet" else np.array_equal(table[name], _printed(kept)))
    assert log.n == 123                                     # the log itself keeps every row


def test_failed_writes_leave_no_file_and_keep_an_earlier_one(logs, tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    log = logs["sagittal"]

    def half_a_parquet(table, where, **kwargs):
        where.write(b"PAR1 half")
        raise OSError("no space left")

    real_savetxt = np.savetxt

    def half_a_table(f, table, **kwargs):
        real_savetxt(f, table[:3], **kwargs)
        raise OSError("no space left")

    monkeypatch.setattr(pq, "write_table", half_a_parquet)
    monkeypatch.setattr(np, "savetxt", half_a_table)
    for name in ("log.parquet", "log.csv"):
        with pytest.raises(OSError, match="no space"):
            write_log(tmp_path / name, log)
    assert os.listdir(tmp_path) == []
    monkeypatch.undo()
    for name in ("log.parquet", "log.csv"):
        write_log(tmp_path / name, log, log_every=10)
    before = {name: (tmp_path / name).read_bytes() for name in ("log.parquet", "log.csv")}
    monkeypatch.setattr(pq, "write_table", half_a_parquet)
    monkeypatch.setattr(np, "savetxt", half_a_table)
    for name in before:
        with pytest.raises(OSError):
            write_log(tmp_path / name, log)
    assert {name: (tmp_path / name).read_bytes() for name in os.listdir(tmp_path)} == before


def test_a_log_needs_a_known_suffix(logs, tmp_path):
    with pytest.raises(ValueError, match=r"\.parquet or \.csv"):
        write_log(tmp_path / "log.txt", logs["sagittal"])
    with pytest.raises(ValueError, match=r"\.parquet or \.csv"):
        read_log_table(tmp_path / "log.json")
    with pytest.raises(ValueError, match="log_every"):
        write_log(tmp_path / "log.csv", logs["sagittal"], log_every=0)
    assert os.listdir(tmp_path) == []


def test_importing_rhex_does_not_import_pyarrow():
    code = ("import sys, rhex.cli.main, rhex.experiments.pronk, rhex.simulation.record, rhex.simulation.log_file; "
            "print('pyarrow' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# --- the commands ---------------------------------------------------------------------------------------------

def test_simulate_writes_parquet_by_default_and_csv_thinned_on_request(run, tmp_path):
    out = tmp_path / "run"
    assert run("simulate", "--duration", 0.05, "--out", out)[0] == 0
    record = json.loads((out / "run.json").read_text())
    assert record["log"] == {"file": "timeseries.parquet", "format": "parquet", "log_every": 10, "rows": 5}
    assert len(read_log_table(out / "timeseries.parquet")["time_s"]) == 5        # 50 steps, every 10th kept
    full = record["summary"]
    assert run("simulate", "--duration", 0.05, "--format", "csv", "--log-every", 4, "--out", out)[0] == 0
    record = json.loads((out / "run.json").read_text())
    assert record["log"] == {"file": "timeseries.csv", "format": "csv", "log_every": 4, "rows": 13}
    assert record["settings"]["format"] == "csv" and record["settings"]["log_every"] == 4
    time = read_log_table(out / "timeseries.csv")["time_s"]
    assert np.allclose(time, np.arange(0, 50, 4) * 1e-3, rtol=0, atol=1e-12)
    assert not (out / "timeseries.parquet").exists()        # the earlier run's log went with its run
    assert record["summary"] == full                        # the summary used every row all the same


def test_pitch_drop_writes_each_trials_log_in_the_format_asked(run, tmp_path):
    out = tmp_path / "pd"
    assert run("pitch-drop", "--moments=0", "--format", "csv", "--log-every", 3, "--out", out)[0] == 0
    table = read_log_table(out / "timeseries_moment_+0Nm.csv")
    assert np.allclose(np.diff(table["time_s"]), 3e-3)
    record = json.loads((out / "pitch_drop.json").read_text())
    assert record["run"]["settings"]["format"] == "csv" and record["run"]["settings"]["log_every"] == 3


@pytest.mark.parametrize("command", [["simulate"], ["pronk"], ["walk"], ["pitch-drop"]])
@pytest.mark.parametrize("argv, words", [
    (["--format", "hdf5"], ["--format", "invalid choice", "parquet", "csv"]),
    (["--log-every", "0"], ["--log-every = 0", "out of range", "whole number >= 1"]),
    (["--log-every", "2.5"], ["--log-every", "'2.5' is not a whole number"]),
])
def test_bad_format_or_log_every_is_refused_and_nothing_is_written(refused, tmp_path, command, argv, words):
    out = tmp_path / "never"
    refused([*command, *argv, "--out", out], words, out)
