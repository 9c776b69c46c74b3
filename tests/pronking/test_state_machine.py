"""The RHexLib-style state machine: table-driven transitions with entry, during and exit actions."""

import pytest

from rhex.control.state_machine import State, StateMachine


def test_transitions_follow_the_table_and_run_entry_and_exit_actions():
    trace = []
    ticks = {"n": 0}

    def during_a():
        ticks["n"] += 1
        return "go" if ticks["n"] == 2 else None

    machine = StateMachine(
        [State("a", during_a, entry=lambda: trace.append("enter a"), exit=lambda: trace.append("exit a")),
         State("b", lambda: None, entry=lambda: trace.append("enter b"))],
        [("a", "go", "b")], "a")
    assert [machine.step(), machine.step(), machine.step()] == ["a", "b", "b"]
    assert trace == ["enter a", "exit a", "enter b"] and machine.index == 1


def test_bad_tables_and_unknown_events_are_refused():
    with pytest.raises(ValueError, match="unknown state"):
        StateMachine([State("a", lambda: None)], [("a", "go", "z")], "a")
    machine = StateMachine([State("a", lambda: "jump")], [], "a")
    with pytest.raises(RuntimeError, match="no transition"):
        machine.step()


def test_an_event_means_what_the_table_says_and_an_unknown_one_names_the_states_events():
    """The same event name leads where each state's row says; a state raising an event it has no row for is
    refused, naming the events it has."""
    clock = {"t": 0}

    def leave_at(t, event):
        return lambda: event if clock["t"] >= t else None

    machine = StateMachine([State("a", leave_at(1, "next")), State("b", leave_at(3, "next")), State("c", lambda: "stop")],
                           [("a", "next", "b"), ("b", "next", "c"), ("b", "stop", "a")], "a")
    seen = []
    for clock["t"] in range(4):
        seen.append(machine.step())
    assert seen == ["a", "b", "b", "c"]
    with pytest.raises(RuntimeError, match="'stop', which has no transition; its events: none"):
        machine.step()
