"""Controllers whose state is arrays with a leading robot axis, so that one of them drives a batch of robots.

A :class:`RowController` keeps its per-robot state in ``rows`` (name -> array, robot axis first; the names
in ``ROW_ARRAYS``, in the order its compiled step takes them). One robot's controller is a batch of one, its
public arrays read as (6,) (:func:`row_view`). :meth:`RowController.stack` concatenates the rows of
controllers of one robot each into one controller over all of them, whose rows the originals then view:
after a batch, each original holds its own robot's final state.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from rhex.control.interface import Controller


def row_view(name: str, doc: str) -> property:
    """A public array of ``rows[name]``: (6,) for a controller of one robot, (R, 6) for one of R."""
    return property(lambda self: self.rows[name][0] if self.robots is None else self.rows[name], doc=doc)


class RowController(Controller):
    """Per-robot state in ``rows``; ``driving`` the robots (of its own) still driven."""

    ROW_ARRAYS: tuple[str, ...] = ()
    CARRIED_AT: dict[str, tuple[str, tuple[int, ...]]] = {}   # a carried state's row array and index in its row
    leg_state = row_view("leg_state", "per leg: the controller's state, an index of ``state_names`` (logged)")

    @leg_state.setter
    def leg_state(self, value: np.ndarray) -> None:      # the base class's zeros: the rows own the states
        pass

    def __init__(self) -> None:
        super().__init__()
        self.driving = np.arange(1)

    @property
    def rows(self) -> dict[str, np.ndarray]:
        """Per robot (first axis), the arrays the controller runs on."""
        return self._rows

    @rows.setter
    def rows(self, rows: dict[str, np.ndarray]) -> None:
        self._rows = rows
        self._arrays = tuple(rows[name] for name in self.ROW_ARRAYS)     # in the compiled step's order

    def stacks_with(self, first: "RowController") -> bool:
        """Whether this controller's robot can join ``first``'s in one controller (its constants alike)."""
        return type(self) is type(first)

    @classmethod
    def stack(cls, controllers: Sequence[Controller]) -> Controller:
        """One controller over the robots of ``controllers`` (of one robot each, all :meth:`stacks_with` the
        first), whose rows the originals then view; others run side by side."""
        first = controllers[0]
        if not all(isinstance(c, RowController) and c.robots is None and c.stacks_with(first) for c in controllers):
            return super().stack(controllers)
        stacked = copy.copy(first)
        stacked.robots = len(controllers)
        stacked.rows = {name: np.concatenate([c.rows[name] for c in controllers]) for name in first.rows}
        stacked.driving = np.arange(len(controllers))
        for i, c in enumerate(controllers):
            c.rows = {name: rows[i:i + 1] for name, rows in stacked.rows.items()}
        return stacked

    def carried(self) -> np.ndarray:
        return np.array([self.rows[array][(0, *at)] for array, at in self.CARRIED_AT.values()])

    def kick(self, robot: int, changes: Sequence[tuple[str, float]]) -> None:
        super().kick(robot, [(name, change) for name, change in changes if name not in self.CARRIED_AT])
        for name, change in changes:
            array, at = self.CARRIED_AT[name]
            self.rows[array][(robot, *at)] += change

    def finish(self, robots: np.ndarray) -> None:
        self.driving = np.setdiff1d(self.driving, robots)
