"""MuJoCo models of RHex generated from the parameter set: the robot apart from the scene (ground surface).

The model kinds (:mod:`rhex.model.kinds`) import no MuJoCo; ``RobotModel`` and ``build_model`` come from
:mod:`rhex.model.build`, which does, imported on first use of one of them, so that MuJoCo-free modules (``from rhex.model import slip``, e.g. the controllers) can be
imported without it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from rhex.model.kinds import MODEL_KINDS, ModelKind, model_kind

if TYPE_CHECKING:
    from rhex.model.build import RobotModel, build_model

__all__ = ["MODEL_KINDS", "ModelKind", "model_kind", "RobotModel", "build_model"]
_LAZY = ("RobotModel", "build_model")


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module("rhex.model.build"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
