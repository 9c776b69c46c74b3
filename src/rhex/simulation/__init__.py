"""The 1 kHz simulation runner, its log and the record of each run's provenance.

The runner and the log import MuJoCo and numba: they are imported on first use of a name below, so
that ``provenance`` can be imported without them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rhex.simulation.log import RunLog
    from rhex.simulation.runner import (BATCH, BodyState, InitialState, Run, Simulation, Stepper, StopCondition,
                                        fitted_sensors, run_batch, run_groups)

_LAZY = {"BATCH": "rhex.simulation.runner", "RunLog": "rhex.simulation.log", "BodyState": "rhex.simulation.runner",
         "InitialState": "rhex.simulation.runner", "Run": "rhex.simulation.runner",
         "Simulation": "rhex.simulation.runner", "Stepper": "rhex.simulation.runner",
         "StopCondition": "rhex.simulation.runner", "fitted_sensors": "rhex.simulation.runner",
         "run_batch": "rhex.simulation.runner", "run_groups": "rhex.simulation.runner"}
__all__ = ["BATCH", "BodyState", "InitialState", "Run", "RunLog", "Simulation", "Stepper", "StopCondition",
           "fitted_sensors", "run_batch", "run_groups"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
