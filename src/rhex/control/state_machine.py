"""Small state machines in the RHexLib style: a transition table, and entry/during/exit actions per state.

A machine is declared by its states and a table of ``(from, event, to)``
rows, so its structure reads at a glance. Each step the current state's
``during`` action runs and returns the name of an event (or None); the table
says where that event leads, running the old state's ``exit`` and the new
state's ``entry``. A state that must leave on a condition raises its own named
event from its own ``during`` (two states needing different exits get two
actions): no action reads the current state to choose its event.

A machine compiled to run over many robots (the pronk's, :mod:`rhex.control.pronk`) keeps the same
table, as the array :func:`transition_table` makes of it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class State:
    name: str
    during: Callable[[], str | None]
    entry: Callable[[], None] | None = None
    exit: Callable[[], None] | None = None


class StateMachine:
    def __init__(self, states: Sequence[State], transitions: Sequence[tuple[str, str, str]], initial: str):
        self.states = {s.name: s for s in states}
        self.names = tuple(s.name for s in states)
        self.table: dict[tuple[str, str], str] = {}
        for src, event, dst in transitions:
            if src not in self.states or dst not in self.states:
                raise ValueError(f"transition {src} --{event}--> {dst} names an unknown state")
            if (src, event) in self.table:
                raise ValueError(f"two transitions from {src} on {event!r}")
            self.table[(src, event)] = dst
        self.state = self.states[initial]
        if self.state.entry:
            self.state.entry()

    @property
    def index(self) -> int:
        """The current state's position in ``names`` (what the log records)."""
        return self.names.index(self.state.name)

    def step(self) -> str:
        """Run the current state's ``during`` action and take the transition its event names."""
        event = self.state.during()
        if event is not None:
            target = self.table.get((self.state.name, event))
            if target is None:
                known = sorted(e for (src, e) in self.table if src == self.state.name)
                raise RuntimeError(f"state {self.state.name} raised {event!r}, which has no transition; "
                                   f"its events: {', '.join(known) or 'none'}")
            if self.state.exit:
                self.state.exit()
            self.state = self.states[target]
            if self.state.entry:
                self.state.entry()
        return self.state.name


def transition_table(states: Sequence[str], events: Sequence[str],
                     transitions: Sequence[tuple[str, str, str]]) -> np.ndarray:
    """The table ``(from, event, to)`` as an array: ``table[state, event]`` is the next state's index in
    ``states``, or -1 where that state has no transition on that event."""
    table = np.full((len(states), len(events)), -1, dtype=np.int64)
    for src, event, dst in transitions:
        if src not in states or dst not in states or event not in events:
            raise ValueError(f"transition {src} --{event}--> {dst} names an unknown state or event")
        if table[states.index(src), events.index(event)] >= 0:
            raise ValueError(f"two transitions from {src} on {event!r}")
        table[states.index(src), events.index(event)] = states.index(dst)
    table.flags.writeable = False
    return table
