"""The layers import one way: each package may import only the layers below it.

    cli -> viewing -> experiments -> plotting -> simulation -> control, estimation, sensing, actuation, model -> params
    envs (the Gymnasium environments) -> experiments' analyses, simulation, control, ...

Controllers never import MuJoCo or the simulation (RHexLib's split: a controller talks to the hardware
abstraction, :mod:`rhex.control.interface`); the figures never import the experiments, which pass them what
they draw (imports under ``if TYPE_CHECKING:``, for annotations only, do not count); estimators are estimators
only; matplotlib is imported in one place; and no module outside ``simulation/`` reads the log's arrays by
position.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src" / "rhex"

# package -> what it must not import (prefixes of module names)
ABOVE = ("rhex.experiments", "rhex.cli", "rhex.viewing", "rhex.envs", "rhex.plotting")   # the layers below see none
FORBIDDEN = {
    "control": ("mujoco", "rhex.simulation", *ABOVE, "rhex.model.build", "matplotlib"),
    "estimation": ("mujoco", "rhex.simulation", *ABOVE, "matplotlib"),
    "sensing": ("rhex.simulation", *ABOVE, "matplotlib"),
    "actuation": ("rhex.simulation", *ABOVE, "matplotlib"),
    "model": ("rhex.simulation", *ABOVE, "rhex.control", "matplotlib"),
    "hardware": ("mujoco", "rhex.simulation", *ABOVE, "matplotlib"),
    "simulation": (*ABOVE, "matplotlib"),
    "plotting": ("rhex.cli", "rhex.viewing", "rhex.envs", "rhex.experiments"),
    "experiments": ("rhex.cli", "rhex.viewing", "rhex.envs", "matplotlib"),
    "viewing": ("rhex.cli", "rhex.envs"),
    "envs": ("rhex.cli", "rhex.viewing", "rhex.plotting", "matplotlib"),
}


def _type_checking(node: ast.AST) -> bool:
    """Whether ``node`` is ``if TYPE_CHECKING:`` or ``if typing.TYPE_CHECKING:``."""
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
            and isinstance(test.value, ast.Name) and test.value.id == "typing"))


def _imports(path: Path) -> set[str]:
    """The absolute imports of ``path``, but not those in the body of an ``if TYPE_CHECKING:`` (annotations only)."""
    names = set()
    nodes = [ast.parse(path.read_text())]
    while nodes:
        node = nodes.pop()
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
        if _type_checking(node):
            nodes.extend([node.test, *node.orelse])
        else:
            nodes.extend(ast.iter_child_nodes(node))
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_a_layer_imports_only_the_layers_below(package):
    crossings = [f"{path.relative_to(SRC)} imports {name}"
                 for path in sorted((SRC / package).rglob("*.py"))
                 for name in sorted(_imports(path))
                 if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN[package])]
    assert not crossings, "\n".join(crossings)


def test_matplotlib_is_imported_in_one_place():
    importers = sorted(str(p.relative_to(SRC)) for p in SRC.rglob("*.py")
                       if any(n.split(".")[0] == "matplotlib" for n in _imports(p)))
    assert importers == ["plotting/__init__.py"]


def test_no_module_outside_the_simulation_reads_the_log_by_position():
    pattern = re.compile(r"\blog\.(qpos|qvel|scalars|motor|imu|energy)\[")
    readers = [f"{p.relative_to(SRC)}:{i}" for p in sorted(SRC.rglob("*.py")) if p.parent.name != "simulation"
               for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert not readers, readers


def test_the_controllers_run_without_mujoco_loaded():
    """Importing every controller module, in a fresh interpreter, loads no MuJoCo: the static check above
    sees each module's own imports, this one also what they pull in."""
    modules = sorted(f"rhex.control.{p.stem}" for p in (SRC / "control").glob("*.py") if p.stem != "__init__")
    code = (f"import sys\nfor m in {modules!r}:\n    __import__(m)\n"
            "assert 'mujoco' not in sys.modules, sorted(m for m in sys.modules if 'mujoco' in m)")
    subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ, "PYTHONPATH": str(SRC.parent)})
