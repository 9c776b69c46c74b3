"""Output folders and files (issue 12, item 6): refused before anything runs when they cannot be written, hold
only the files of the run that wrote them, are written atomically, and Ctrl-C exits 130 with the partial log."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

import rhex
from rhex import files
from rhex.cli import output
from rhex.cli.output import OutputFolder
from rhex.tables import write_csv
from rhex.plotting import save_figure
from rhex.simulation import Simulation
from rhex.simulation.log_file import read_log_table

MANIFEST = OutputFolder.MANIFEST

# Every command that writes a run's files to --out DIR, with options that keep it cheap where it does run.
RUN_COMMANDS = [
    ["simulate"], ["drop-test"], ["pronk"], ["return-map"], ["speed-trials"], ["surfaces"], ["walk"],
    ["walk-sweep"], ["energetics"], ["current", "validate"], ["attitude-trials"], ["pitch-drop"], ["pitch-pronk"],
]
IDS = [" ".join(c) for c in RUN_COMMANDS]


def _contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture()
def nothing_runs(monkeypatch):
    """Any simulation fails the test: a refusal must come before anything runs."""
    def fail(*args, **kwargs):
        raise AssertionError("a simulation ran before the output was refused")
    monkeypatch.setattr(Simulation, "run", fail)


# --- refused up front -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("command", RUN_COMMANDS, ids=IDS)
def test_empty_out_is_refused(refused, tmp_path, monkeypatch, nothing_runs, command):
    monkeypatch.chdir(tmp_path)                     # '' would have meant this folder
    refused([*command, "--out", ""], ["--out", "empty"])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", RUN_COMMANDS, ids=IDS)
def test_out_that_is_a_file_is_refused(refused, tmp_path, nothing_runs, command):
    path = tmp_path / "a_file"
    path.write_text("keep")
    refused([*command, "--out", path], ["--out", "is a file"])
    assert path.read_text() == "keep"


@pytest.mark.parametrize("command", RUN_COMMANDS, ids=IDS)
def test_foreign_non_empty_folder_is_refused_and_untouched(refused, tmp_path, nothing_runs, command):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("my notes")
    (folder / "timeseries.csv").write_text("not rhex's")
    before = _contents(folder)
    line = refused([*command, "--out", folder], ["--out", str(folder), "rhex did not write", "new or empty folder",
                                                 "one rhex wrote"])
    assert MANIFEST in line
    assert _contents(folder) == before


@pytest.mark.parametrize("command", RUN_COMMANDS, ids=IDS)
def test_unwritable_existing_folder_is_refused_before_running(refused, tmp_path, monkeypatch, nothing_runs, command):
    """chmod 555 does not stop root (the tests run as root here), so the folder is made unwritable to the
    refusal's own check, os.access, instead; a real chmod is tested below where it takes effect."""
    folder = tmp_path / "locked"
    folder.mkdir()
    real_access = os.access
    monkeypatch.setattr(output.os, "access", lambda path, mode, **kw:
                        False if Path(path) == folder and mode & os.W_OK else real_access(path, mode, **kw))
    refused([*command, "--out", folder], ["--out", "cannot be written"])
    assert list(folder.iterdir()) == []


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes into a chmod 555 folder anyway")
def test_chmod_555_folder_is_refused(refused, tmp_path, nothing_runs):
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        refused(["drop-test", "--out", folder], ["--out", "cannot be written"])
    finally:
        folder.chmod(0o755)


def test_out_under_a_file_is_refused(refused, tmp_path, nothing_runs):
    """A place no one can write, root included: a folder below a file."""
    (tmp_path / "a_file").write_text("keep")
    refused(["drop-test", "--out", tmp_path / "a_file" / "run"], ["--out", "cannot write under"])


def test_manifest_naming_files_outside_the_folder_is_refused(refused, tmp_path, nothing_runs):
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / MANIFEST).write_text(json.dumps({"files": ["../outside.txt"]}))
    refused(["drop-test", "--out", folder], ["--out", MANIFEST])
    assert outside.read_text() == "keep"


@pytest.mark.parametrize("argv, option", [
    (["gyro", "calibrate", "--gyro", "vg941-3d", "--out"], "--out"),
    (["gyro", "calibrate", "--gyro", "vg941-3d", "--out", "cal.json", "--figure"], "--figure"),
    (["gyro", "integrate", "--log", "log.csv", "--out"], "--out"),
    (["drive", "pwm", "--csv"], "--csv"),
])
def test_single_file_options_refuse_empty_folder_and_unwritable_places(refused, tmp_path, monkeypatch, argv, option):
    monkeypatch.chdir(tmp_path)
    Path("log.csv").write_text("time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,0,0,0\n0.1,0,0,0\n")
    Path("a_file").write_text("keep")
    suffix = ".png" if option == "--figure" else ".csv"
    folder = f"folder{suffix}"          # a folder named as the file would be (--figure checks the suffix first)
    Path(folder).mkdir()
    refused([*argv, ""], [option, "empty"])
    refused([*argv, folder], [option, "is a folder"])
    refused([*argv, f"a_file/x{suffix}"], [option, "cannot write under"])
    assert sorted(os.listdir()) == ["a_file", folder, "log.csv"] and os.listdir(folder) == []


def test_a_name_too_long_is_refused(refused, tmp_path, nothing_runs):
    refused(["drop-test", "--out", tmp_path / ("a" * 300)], ["--out", "File name too long"])


def test_a_refusal_after_the_run_leaves_nothing_written(refused, tmp_path):
    """--video of a run too short for one frame is refused once the run has written its log and figures: they and
    the folders the run made are removed again."""
    out = tmp_path / "new" / "run"
    refused(["simulate", "--duration", "0.001", "--video", "--out", out], ["too short for one frame"])
    assert os.listdir(tmp_path) == []


def test_a_write_that_fails_after_the_checks_names_the_file_and_leaves_nothing(refused, tmp_path, monkeypatch):
    """A file the checks let through that cannot be written after all (here the figure: its write fails as on
    a full disk): one line naming it, exit 2, and what the run wrote before it removed."""
    import rhex.files

    create = rhex.files._create_temporary

    def fail_on_png(path):
        if path.suffix == ".png":
            raise OSError(28, "No space left on device", str(path))
        return create(path)

    monkeypatch.setattr(rhex.files, "_create_temporary", fail_on_png)
    monkeypatch.chdir(tmp_path)
    refused(["gyro", "calibrate", "--gyro", "rd2100", "--out", "cal.json", "--figure", "cal.png"],
            ["cal.png", "No space left on device"])
    assert os.listdir(tmp_path) == []


# --- a reused folder holds only the new run's files -----------------------------------------------------------

def test_reused_folder_holds_only_the_new_runs_files(run, tmp_path):
    """``rhex pitch-drop`` then ``rhex pitch-drop --moments=...`` with other moments: the first run's per-moment
    files go; a file the user put in the folder stays."""
    out = tmp_path / "pd"
    assert run("pitch-drop", "--moments=0", "--out", out)[0] == 0
    first = set(os.listdir(out))
    assert {"timeseries_moment_+0Nm.parquet", "moment_+0Nm.png", "pitch_drop.csv", MANIFEST} <= first
    (out / "notes.txt").write_text("mine")
    assert run("pitch-drop", "--moments=50", "--out", out)[0] == 0
    written = json.loads((out / MANIFEST).read_text())["files"]
    assert sorted(written) == sorted(["pitch_drop.csv", "pitch_drop.json", "timeseries_moment_+50Nm.parquet",
                                      "moment_+50Nm.png", "pitch_drop_all.png"])
    assert set(os.listdir(out)) == {*written, MANIFEST, "notes.txt"}
    assert (out / "notes.txt").read_text() == "mine"


def test_empty_existing_folder_is_used_and_gets_a_manifest(run, tmp_path):
    assert run("drop-test", "--drops", 1, "--out", tmp_path)[0] == 0
    assert sorted(json.loads((tmp_path / MANIFEST).read_text())["files"]) == ["drop_test.csv", "drop_test.json"]
    assert sorted(os.listdir(tmp_path)) == sorted([MANIFEST, "drop_test.csv", "drop_test.json"])


def test_output_folder_object(tmp_path):
    """The reusable object: the manifest follows each write, files outside the folder are not listed, and
    starting again clears what the previous start wrote."""
    folder = OutputFolder(tmp_path / "out")
    assert not folder.path.exists()                 # checking writes nothing
    with folder:
        files.write_text(folder / "a.txt", "a")
        write_csv(folder / "b.csv", [{"x": 1}], ["x"])
        files.write_text(tmp_path / "elsewhere.txt", "e")
        assert json.loads((folder / MANIFEST).read_text())["files"] == ["a.txt", "b.csv"]
    files.write_text(folder / "after.txt", "not recorded once stopped")
    with OutputFolder(tmp_path / "out") as again:
        assert sorted(os.listdir(again.path)) == ["after.txt"]
        files.write_text(again / "c.txt", "c")
    assert sorted(os.listdir(tmp_path / "out")) == [MANIFEST, "after.txt", "c.txt"]
    assert (tmp_path / "elsewhere.txt").exists()


# --- atomic writes --------------------------------------------------------------------------------------------

def _rows_then_fail():
    yield {"x": 1}
    yield {"x": 2}
    raise RuntimeError("disk on fire")


def test_csv_that_fails_midway_leaves_no_file_and_no_temporary(tmp_path):
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_csv(tmp_path / "table.csv", _rows_then_fail(), ["x"])
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "table.csv").write_text("x\n0\n")           # an earlier, complete file is kept whole
    with pytest.raises(RuntimeError):
        write_csv(tmp_path / "table.csv", _rows_then_fail(), ["x"])
    assert os.listdir(tmp_path) == ["table.csv"] and (tmp_path / "table.csv").read_text() == "x\n0\n"


def test_interrupted_write_leaves_no_file_and_no_temporary(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with files.atomic_open(tmp_path / "run.json") as f:
            f.write("{\"complete\": ")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_figure_that_fails_midway_leaves_no_file_and_no_temporary(tmp_path, monkeypatch):
    def half_a_png(self, fname, **kwargs):
        fname.write(b"\x89PNG\r\n\x1a\n half")
        raise OSError("no space left")

    monkeypatch.setattr(plt.Figure, "savefig", half_a_png)
    fig, _ = plt.subplots()
    with pytest.raises(OSError, match="no space"):
        save_figure(fig, tmp_path / "figure.png")
    assert list(tmp_path.iterdir()) == []
    assert not plt.fignum_exists(fig.number)                  # closed all the same


# --- Ctrl-C ---------------------------------------------------------------------------------------------------

class _CtrlCBar:
    """A progress bar whose update is where Ctrl-C lands, once ``after`` updates have passed."""

    def __init__(self, after: int):
        self.n, self.after = 0, after

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def update(self, step):
        self.after -= 1
        if self.after < 0:
            raise KeyboardInterrupt
        self.n += step


@pytest.mark.parametrize("log_options, name, every", [([], "timeseries.parquet", 10),
                                                      (["--format", "csv", "--log-every", "3"], "timeseries.csv", 3)])
def test_ctrl_c_in_a_run_keeps_the_partial_log_and_exits_130(run, tmp_path, monkeypatch, log_options, name, every):
    bar = _CtrlCBar(after=20)
    monkeypatch.setattr("rhex.cli.driver._Progress.__call__", lambda self, done, total: bar.update(done - bar.n))
    out = tmp_path / "run"
    status, stdout, stderr = run("simulate", "--duration", 1, *log_options, "--out", out)
    assert status == 130 and stdout == ""
    assert len(stderr.splitlines()) == 1 and stderr.startswith("rhex: interrupted at t = ")
    assert "partial log" in stderr and str(out) in stderr
    record = json.loads((out / "run.json").read_text())
    assert record["complete"] is False and record["failure"]["cause"] == "interrupted"
    assert record["log"]["file"] == name and record["log"]["log_every"] == every
    steps = round(record["simulated_time_s"] * 1000)
    assert 0 < steps < 1000 and len(read_log_table(out / name)["time_s"]) == len(range(0, steps, every))
    assert sorted(json.loads((out / MANIFEST).read_text())["files"]) == sorted(["run.json", name])
    monkeypatch.undo()
    assert run("simulate", "--duration", 0.05, "--out", out)[0] == 0        # and the folder can be reused
    assert sorted(json.loads((out / MANIFEST).read_text())["files"]) == sorted(
        ["timeseries.parquet", "run.json", "body_motion.png", "leg_angles.png", "electrical.png"])


def test_ctrl_c_in_a_multi_run_experiment_exits_130_leaving_no_files(run, tmp_path, monkeypatch):
    bar = _CtrlCBar(after=0)
    monkeypatch.setattr("rhex.cli.driver._Progress.__call__", lambda self, done, total: bar.update(done - bar.n))
    out = tmp_path / "drops"
    status, stdout, stderr = run("drop-test", "--drops", 2, "--out", out)
    assert (status, stdout, stderr) == (130, "", "rhex: interrupted\n")
    assert not out.exists() or list(out.iterdir()) == []


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to see how far the run got")
def test_real_ctrl_c_of_pronk(tmp_path):
    """SIGINT to ``python -m rhex pronk``, sent once the run has used 2 s of CPU past making its folder (the
    machine may be busy; wall time says little): exit 130, one line, run.json incomplete beside its log. A short
    pronk first fills the compiled kernels' cache, so that those 2 s are the run's own and not its compiling (on a
    fresh install compiling alone took longer), and the run is long enough not to end in them (2 s of CPU took a
    run to 40-70 s of its time)."""
    duration = 150.0
    out = tmp_path / "pronk"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(rhex.__file__).parents[1]),
                                                        os.environ.get("PYTHONPATH", "")])}
    subprocess.run([sys.executable, "-m", "rhex", "pronk", "--duration", "4", "--out", str(tmp_path / "warm")],
                   capture_output=True, env=env, check=True, timeout=300)
    child = subprocess.Popen([sys.executable, "-m", "rhex", "pronk", "--duration", f"{duration:g}", "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not out.exists():
            assert child.poll() is None and time.monotonic() < deadline, child.communicate()
            time.sleep(0.05)
        started = _cpu_seconds(child.pid)
        while _cpu_seconds(child.pid) < started + 2.0:
            assert child.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert child.returncode == 130, stderr
    assert stdout == ""
    assert len(stderr.splitlines()) == 1 and stderr.startswith("rhex: interrupted at t = "), stderr
    record = json.loads((out / "run.json").read_text())
    assert record["complete"] is False and record["failure"]["cause"] == "interrupted"
    assert 0.0 < record["simulated_time_s"] < duration
    rows = len(read_log_table(out / "timeseries.parquet")["time_s"])
    assert rows == len(range(0, round(record["simulated_time_s"] * 1000), 10))     # every 10th step kept
    assert sorted(os.listdir(out)) == sorted([MANIFEST, "run.json", "timeseries.parquet"])
