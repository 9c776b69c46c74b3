"""What a run records about itself: parameters, seed, package versions and the git revision."""

from __future__ import annotations

import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from rhex.params import RobotParams

_PACKAGES = ("rhex", "mujoco", "numpy", "scipy", "numba", "matplotlib", "pyarrow")


def versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def git_revision() -> str:
    """The source tree's commit (with '-dirty' if it has local changes), or 'unknown' outside a checkout."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return rev.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run_record(params: RobotParams, *, seed: int, command: list[str] | None = None, **extra: Any) -> dict[str, Any]:
    """The provenance block of ``run.json``."""
    return {"command": command if command is not None else sys.argv, "seed": seed, "versions": versions(),
            "git_revision": git_revision(), "params": params.to_dict(), **extra}
