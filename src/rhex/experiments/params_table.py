"""The robot's parameter set as a table: every value with its unit, allowed range and source (Table 1, Table 9, ...).

Command: ``rhex params show`` (:data:`EXPERIMENT`): the parameters after ``--legs`` and any ``--params``/``--set``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.params import RobotParams, describe
from rhex.settings import Settings


@dataclass(frozen=True)
class ShowSettings(Settings):
    """None: the table shows the parameters the command line gives."""


def params_table(params: RobotParams, settings: ShowSettings = ShowSettings(), *, seed: int = 0,
                 progress: Progress | None = None) -> ParamsTable:
    """The parameters, to show."""
    return ParamsTable(params)


@dataclass
class ParamsTable(Result):
    """Every parameter: key, value, unit, allowed range and source; the JSON is ``{group: {name: value}}``."""

    params: RobotParams

    title = "RHex parameters (SI units)"
    columns = ("key", "value", "unit", "allowed", "doc")

    def to_json(self) -> dict[str, Any]:
        return self.params.to_dict()

    def rows(self) -> list[dict[str, Any]]:
        values = self.params.to_dict()
        rows = []
        for row in describe():
            group, name = row["key"].split(".")
            rows.append({**row, "value": values[group][name]})
        return rows


EXPERIMENT = register(Experiment(
    name="params show",
    description="Print every parameter (after the --legs set and any --params/--set overrides) with unit, allowed "
                "range and source.",
    settings=ShowSettings, run=params_table, legs="radial", seed=False))
