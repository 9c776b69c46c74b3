"""Start-up: listing the commands imports no experiment and none of the heavy libraries, and a command imports
only what it runs (this checks what is imported; timings belong in benchmarks/)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import rhex
from rhex.cli.main import main
from rhex.experiments import contract

HEAVY = ("mujoco", "numba", "matplotlib", "scipy", "pandas")


def _imported(code: str) -> list[str]:
    """The modules imported once ``code`` has run in a fresh interpreter (on the rhex these tests import);
    what the code prints, and a --help's exit, are swallowed."""
    script = ("import contextlib, io, json, sys\n"
              "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
              "    try:\n"
              + "".join(f"        {line}\n" for line in code.splitlines()) +
              "    except SystemExit:\n"
              "        pass\n"
              "print(json.dumps(sorted(sys.modules)))\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(rhex.__file__).parents[1]),
                                                        os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout)


def _experiments(modules: list[str]) -> set[str]:
    return {m for m in modules if m.startswith("rhex.experiments.") and m != "rhex.experiments.contract"}


def test_the_command_list_imports_no_experiment_and_no_heavy_library():
    groups = sorted({name.split()[0] for name in contract.MODULES if " " in name})
    modules = _imported("from rhex.cli.main import build_parser, main\n"
                        "build_parser().format_help()\n"
                        + "".join(f"main([{group!r}, '--help'])\n" for group in groups))
    assert not _experiments(modules)
    assert not [m for m in modules if m.split(".")[0] in HEAVY]


def test_slip_imports_its_experiment_only_and_no_simulation_library():
    modules = _imported("from rhex.cli.main import main\nassert main(['slip', '--json']) == 0")
    assert _experiments(modules) == {"rhex.experiments.slip_model"}
    assert not [m for m in modules if m.split(".")[0] in ("mujoco", "numba", "matplotlib", "pandas")
                or m.startswith("scipy.signal")]


def test_a_group_lists_its_commands_with_their_help_lines_from_the_table(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["drive", "--help"])
    assert exit_.value.code == 0
    shown = " ".join(capsys.readouterr().out.split())
    for name in [name for name in contract.MODULES if name.startswith("drive ")]:
        assert f"{name.split()[1]} {contract.MODULES[name][1]}" in shown


def test_every_built_in_experiment_has_the_help_line_of_the_table():
    for name, (_, help_line) in contract.MODULES.items():
        assert contract.load(name).help == help_line
