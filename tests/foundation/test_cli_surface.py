"""The command line's surface, pinned: every command keeps its name, options, defaults, JSON keys and figures.

``cli_surface.json`` (next to this file) is a snapshot, generated from the code, of

* ``options``: for every subcommand of ``rhex``, nested ones included under their path (``"gyro calibrate"``,
  ``"drive pwm"``, ``"params show"``), each option's option strings, ``dest``, ``default`` (Paths as strings),
  ``choices``, argparse action class (``_StoreAction``, ``_StoreTrueAction``, ``_AppendAction``, ...), ``nargs``
  and ``required``; ``-h/--help`` is left out;
* ``runs``: for the commands that print ``--json`` and are quick with small settings, the argv used, the key
  structure of the JSON on stdout (sorted key paths; dict keys joined with ``.``, list elements as ``[]`` with
  the union of the elements' structures, e.g. ``drops[].stance_time_ms``) and the sorted relative names of the
  files the command writes under ``{out}`` (the hidden manifest ``.rhex-outputs.json`` included). Values are
  not compared, only keys and file names.

In a stored argv, ``{out}`` stands for a fresh folder under pytest's ``tmp_path`` and ``{in}`` for a folder
holding the run's ``inputs`` (file name -> text, written before the run).

Every command with ``--json`` is in ``runs``; ``slip``, ``params show``, ``drive ...`` and ``gyro presets`` write
no files (their file list is empty). No command was left out of ``runs`` for being slow: each runs with small
settings (``--runs 1``, ``--drops 1``, short ``--duration``; ``pronk`` needs ``--duration`` of at least ~3.7 s).

Regenerating the snapshot::

    PYTHONPATH=src python3 tests/foundation/test_cli_surface.py --regenerate

WARNING: regenerate only for a deliberate change of the command line (a new command or option, a renamed
JSON key), and review the diff of ``cli_surface.json``: a regenerated snapshot proves nothing about the code
that generated it. A refactor that is meant to keep the surface must pass this test against the OLD snapshot.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import tempfile
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

SNAPSHOT = Path(__file__).with_name("cli_surface.json")

# The argv each run uses; read by --regenerate only (the test reruns the argv stored in the snapshot).
RUNS: dict[str, dict] = {
    "params show": {"argv": ["params", "show", "--json"]},
    "simulate": {"argv": ["simulate", "--duration", "0.3", "--seed", "4", "--json", "--out", "{out}"]},
    "simulate --model 3d": {"argv": ["simulate", "--model", "3d", "--duration", "0.3", "--seed", "4", "--json",
                                     "--out", "{out}"]},
    "drop-test": {"argv": ["drop-test", "--drops", "1", "--json", "--out", "{out}"]},
    "drive pwm": {"argv": ["drive", "pwm", "--json", "--csv", "{out}/pwm.csv"]},
    "drive filter": {"argv": ["drive", "filter", "--json", "--csv", "{out}/filter.csv"]},
    "drive heatsink": {"argv": ["drive", "heatsink", "--json", "--csv", "{out}/heatsink.csv"]},
    "slip": {"argv": ["slip", "--json"]},
    "pronk": {"argv": ["pronk", "--duration", "3.8", "--json", "--out", "{out}"]},
    "return-map": {"argv": ["return-map", "--forward-speed", "0.6", "--damping", "16.28", "--compliance-angle", "34.38",
                            "--json", "--out", "{out}"]},
    "speed-trials": {"argv": ["speed-trials", "--runs", "1", "--timeout", "5", "--json", "--out", "{out}"]},
    "surfaces": {"argv": ["surfaces", "--runs", "1", "--timeout", "5", "--json", "--out", "{out}"]},
    "gyro calibrate": {"argv": ["gyro", "calibrate", "--gyro", "vg941-3d", "--out", "{out}/calibration.json",
                                "--figure", "{out}/calibration.png", "--json"]},
    "gyro integrate": {
        "argv": ["gyro", "integrate", "--log", "{in}/still.csv", "--out", "{out}/attitude.csv", "--json"],
        "inputs": {"still.csv": "time_s,rate_x_dps,rate_y_dps,rate_z_dps\n0,0,0,0\n0.5,0,0,0\n1.0,0,0,0\n"},
    },
    "gyro presets": {"argv": ["gyro", "presets", "--json"]},
    "current validate": {"argv": ["current", "validate", "--duration", "1.5", "--json", "--out", "{out}"]},
    "walk": {"argv": ["walk", "--duration", "2.3", "--seed", "3", "--json", "--out", "{out}"]},
    "walk-sweep": {"argv": ["walk-sweep", "--periods", "0.3,0.45", "--sweeps", "40", "--duration", "2.5", "--json",
                            "--out", "{out}"]},
    "energetics": {"argv": ["energetics", "--duration", "3", "--settle", "1", "--json", "--out", "{out}"]},
    "pitch-drop kinematic": {"argv": ["pitch-drop", "--method", "kinematic", "--moments=-100,0,100",
                                      "--touchdown-angle", "10", "--json", "--out", "{out}"]},
    "pitch-drop plane": {"argv": ["pitch-drop", "--method", "plane", "--planes=-1,0,1", "--middle-angle", "15",
                                  "--json", "--out", "{out}"]},
    "attitude-trials": {"argv": ["attitude-trials", "--gyro", "vg941-3d", "--trials", "1", "--duration-short", "1",
                                 "--duration-long", "1", "--controller", "stand", "--json", "--out", "{out}"]},
    "pitch-pronk": {"argv": ["pitch-pronk", "--runs", "1", "--methods", "none,kinematic", "--timeout", "3", "--json",
                             "--out", "{out}"]},
    "stability": {"argv": ["stability", "--warm-up", "3", "--newton", "0", "--grid", "3", "--basin-time", "1",
                           "--rough-runs", "1", "--rough-duration", "5", "--json", "--out", "{out}"]},
    "robustness": {"argv": ["robustness", "--runs", "1", "--duration", "12.5", "--json", "--out", "{out}"]},
    "optimize": {"argv": ["optimize", "--budget", "2", "--seeds", "1", "--workers", "1", "--study", "{out}/s.journal",
                          "--json", "--out", "{out}"]},
    "video": {"argv": ["video", "{in}", "--fps", "10", "--json", "--out", "{out}/video.mp4"], "inputs": None},
    "report": {"argv": ["report", "{in}", "--no-video", "--json", "--out", "{out}/report.html"], "inputs": None},
}


def _tiny_run_folder() -> dict[str, str]:
    """The files of a two-row sagittal run (what ``rhex simulate`` writes, cut down): the input of video and
    report."""
    columns = ["time_s", "x_m", "z_m", "pitch_rad"] + [f"leg{i}_{q}" for i in range(1, 7) for q in ("angle_rad", "state")] \
        + [f"{leg}_{q}" for leg in ("front", "middle", "rear") for q in ("compression_m", "contact")]
    row = {"time_s": 0.0, "z_m": 0.15}
    lines = [",".join(columns)] + [",".join(str(row.get(c, 0.0) + (0.1 * k if c == "time_s" else 0.0)) for c in columns)
                                   for k in range(2)]
    record = {"experiment": "simulate", "model": "sagittal", "params": {}, "log": {"file": "timeseries.csv"},
              "simulated_time_s": 0.2}
    return {"run.json": json.dumps(record), "timeseries.csv": "\n".join(lines) + "\n"}


RUNS["video"]["inputs"] = RUNS["report"]["inputs"] = _tiny_run_folder()


# ---- (a) options -----------------------------------------------------------------------------------------------

def _jsonable(value):
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return repr(value)


def option_surface() -> dict[str, list[dict]]:
    """{command path: [option, ...]} for every subcommand of ``rhex``, nested ones included."""
    from rhex.cli.main import build_parser

    surface: dict[str, list[dict]] = {}

    def walk(parser: argparse.ArgumentParser, path: list[str]) -> None:
        options, subparsers = [], None
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if isinstance(action, argparse._SubParsersAction):
                subparsers = action
                continue
            options.append({
                "option_strings": list(action.option_strings),
                "dest": action.dest,
                "default": _jsonable(action.default),
                "choices": None if action.choices is None else _jsonable(list(action.choices)),
                "action": type(action).__name__,
                "nargs": action.nargs,
                "required": bool(action.required),
            })
        if path:
            surface[" ".join(path)] = options
        if subparsers is not None:
            for name, sub in subparsers.choices.items():
                walk(sub, path + [name])

    walk(build_parser(), [])
    return surface


# ---- (b) JSON keys and files -----------------------------------------------------------------------------------

def key_paths(value, prefix: str = "") -> set[str]:
    """Key paths of a JSON value: dict keys joined with '.', list elements as '[]' (union over the elements).
    A leaf, an empty dict or an empty list gives its own path."""
    if isinstance(value, dict) and value:
        paths: set[str] = set()
        for k, v in value.items():
            paths |= key_paths(v, f"{prefix}.{k}" if prefix else str(k))
        return paths
    if isinstance(value, list) and value:
        paths = set()
        for v in value:
            paths |= key_paths(v, f"{prefix}[]")
        return paths
    return {prefix}


def _argv(argv: list[str], out: Path, inputs: Path) -> list[str]:
    return [a.replace("{out}", str(out)).replace("{in}", str(inputs)) for a in argv]


def _prepare(tmp: Path, run: dict) -> tuple[Path, Path]:
    out, inputs = tmp / "out", tmp / "in"
    inputs.mkdir(parents=True, exist_ok=True)
    for name, text in run.get("inputs", {}).items():
        (inputs / name).write_text(text)
    return out, inputs


def _files(out: Path) -> list[str]:
    if not out.exists():
        return []
    return sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())


def _structure(stdout: str) -> list[str]:
    return sorted(key_paths(json.loads(stdout)))


def _diff(what: str, expected: list, actual: list) -> str:
    added = sorted(set(actual) - set(expected), key=str)
    removed = sorted(set(expected) - set(actual), key=str)
    return f"{what}: added {added}, removed {removed}"


# ---- tests -----------------------------------------------------------------------------------------------------

def _snapshot() -> dict:
    return json.loads(SNAPSHOT.read_text())


_SNAP = _snapshot() if SNAPSHOT.exists() else {"options": {}, "runs": {}}


def test_same_commands():
    actual, expected = set(option_surface()), set(_SNAP["options"])
    assert actual == expected, _diff("commands", sorted(expected), sorted(actual))


def test_every_json_command_has_a_run():
    """A new command with --json needs an entry in RUNS (and a deliberate --regenerate)."""
    argvs = [r["argv"] for r in _SNAP["runs"].values()]
    with_json = {path for path, opts in option_surface().items() if any("--json" in o["option_strings"] for o in opts)}
    missing = [p for p in sorted(with_json) if not any(a[:len(p.split())] == p.split() for a in argvs)]
    assert not missing, f"commands with --json but no stored run: {missing}"


@pytest.mark.parametrize("command", sorted(_SNAP["options"]))
def test_options(command):
    actual_all = option_surface()
    assert command in actual_all, f"command 'rhex {command}' removed"
    expected = {"/".join(o["option_strings"]) or o["dest"]: o for o in _SNAP["options"][command]}
    actual = {"/".join(o["option_strings"]) or o["dest"]: o for o in actual_all[command]}
    assert set(expected) == set(actual), \
        _diff(f"options of 'rhex {command}'", list(expected), list(actual))
    changed = {name: {k: (expected[name][k], actual[name].get(k)) for k in expected[name]
                      if expected[name][k] != actual[name].get(k)}
               for name in expected}
    changed = {name: c for name, c in changed.items() if c}
    assert not changed, f"options of 'rhex {command}' changed (snapshot, now): {changed}"


@pytest.mark.parametrize("name", sorted(_SNAP["runs"]))
def test_json_keys_and_files(name, tmp_path, capsys):
    from rhex.cli.main import main

    run = _SNAP["runs"][name]
    out, inputs = _prepare(tmp_path, run)
    capsys.readouterr()
    status = main(_argv(run["argv"], out, inputs))
    captured = capsys.readouterr()
    assert status == 0, f"rhex {' '.join(run['argv'])} exited {status}: {captured.err}"
    keys = _structure(captured.out)
    assert keys == run["json_keys"], _diff(f"JSON keys of 'rhex {' '.join(run['argv'])}'", run["json_keys"], keys)
    files = _files(out)
    assert files == run["files"], _diff(f"files of 'rhex {' '.join(run['argv'])}'", run["files"], files)


# ---- regeneration ----------------------------------------------------------------------------------------------

def regenerate() -> None:
    import time

    from rhex.cli.main import main

    snapshot = {"options": option_surface(), "runs": {}}
    for name, run in RUNS.items():
        with tempfile.TemporaryDirectory() as tmp:
            out, inputs = _prepare(Path(tmp), run)
            stdout, stderr = io.StringIO(), io.StringIO()
            start = time.perf_counter()
            with redirect_stdout(stdout), redirect_stderr(stderr):
                status = main(_argv(run["argv"], out, inputs))
            took = time.perf_counter() - start
            if status != 0:
                raise SystemExit(f"rhex {' '.join(run['argv'])} exited {status}: {stderr.getvalue()}")
            entry = {"argv": run["argv"]}
            if "inputs" in run:
                entry["inputs"] = run["inputs"]
            entry["json_keys"] = _structure(stdout.getvalue())
            entry["files"] = _files(out)
            snapshot["runs"][name] = entry
            print(f"{took:6.2f} s  {name}", file=sys.stderr)
    SNAPSHOT.write_text(json.dumps(snapshot, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {SNAPSHOT}", file=sys.stderr)


if __name__ == "__main__":
    if sys.argv[1:] != ["--regenerate"]:
        raise SystemExit(__doc__)
    regenerate()
