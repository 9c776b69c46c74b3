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


def test_the_compiled_kernels_cache_is_named_after_every_kernel_source(tmp_path):
    """numba checks only a kernel's own file; the cache folder's name hashes every file holding a kernel, so a
    change in one called from another (the PD servo, called by the pronk's and the tripod's steps) makes a new
    folder, and so a recompile of all; a change elsewhere keeps it."""
    import shutil

    import rhex

    copy = tmp_path / "src"
    shutil.copytree(Path(rhex.__file__).parent, copy / "rhex", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), "PYTHONPATH": str(copy)}
    env.pop("NUMBA_CACHE_DIR", None)

    def folder() -> Path:
        code = "import rhex, numba; print(numba.config.CACHE_DIR)"
        return Path(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                   check=True, cwd=tmp_path).stdout.strip())

    first = folder()
    assert first.parent == tmp_path / "cache" / "rhex" and first.name.startswith("numba-")
    with open(copy / "rhex" / "errors.py", "a") as f:             # no kernel in it
        f.write("\n# an edit\n")
    assert folder() == first
    with open(copy / "rhex" / "control" / "pd.py", "a") as f:     # a kernel the controllers' kernels call
        f.write("\n# an edit\n")
    assert folder() != first
