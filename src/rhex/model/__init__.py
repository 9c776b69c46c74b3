"""MuJoCo models of RHex generated from the parameter set: the robot apart from the scene (ground surface).

The names below come from :mod:`rhex.model.build`, which imports MuJoCo; it is imported on first use of
one of them, so that MuJoCo-free modules (``from rhex.model import slip``, e.g. the controllers) can be
imported without it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rhex.model.build import MODEL_KINDS, RobotModel, build_model

__all__ = ["MODEL_KINDS", "RobotModel", "build_model"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        value = getattr(importlib.import_module("rhex.model.build"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
