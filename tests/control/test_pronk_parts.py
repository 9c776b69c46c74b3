"""The pronk assembled from the shared parts: its groups' machines (Fig. 39), the pitch hook, the room circuit."""

import numpy as np
import pytest

from rhex.control.interface import Sensors
from rhex.control.legs import BACK_TWO, FRONT_FOUR
from rhex.control.pd import PDServo
from rhex.control.pronk import (ENTRY, EVENTS, EXIT, NEXT, PHASES, STATES, TABLE7_FRONT, TRANSITIONS,
                                  PronkController, RoomCircuit)
from rhex.params import LEG_SETS, RobotParams

P = RobotParams().with_overrides(LEG_SETS["four-bar"])


def drive(ctl, t_end, period=1e-3):
    """Open loop on perfect readings of the controller's own targets (no MuJoCo): times, targets, front states."""
    sensors = Sensors(bus_voltage=24.0)
    rows = []
    for k in range(int(round(t_end / period))):
        sensors.time = k * period
        ctl.step(sensors)
        sensors.leg_angle = ctl.target.copy()
        rows.append((sensors.time, ctl.target.copy(), STATES[ctl.leg_state[0]]))
    return rows


def test_the_machine_is_its_transition_table_and_the_log_codes_are_states():
    for src, event, dst in TRANSITIONS:
        assert NEXT[STATES.index(src), EVENTS.index(event)] == STATES.index(dst)
    assert (NEXT >= 0).sum() == len(TRANSITIONS)                      # no transition but the table's
    assert all((NEXT[i] >= 0).any() for i in range(len(STATES)))      # every state can be left
    assert set(PHASES) == set(STATES) and set(ENTRY) | set(EXIT) <= set(STATES)


def test_the_sweep_splits_and_ends_by_its_own_events():
    rows = drive(PronkController(P, start_time=0.1), 0.1 + 0.4 + 0.2)
    states = [s for _, _, s in rows]
    assert [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]] == \
        ["stand", "crouch", "stance_1", "stance_2", "flight"]
    g = TABLE7_FRONT
    t_stance = next(t for t, _, s in rows if s == "stance_1")
    t_split = next(t for t, _, s in rows if s == "stance_2")
    t_flight = next(t for t, _, s in rows if s == "flight")
    assert t_split - t_stance == pytest.approx(np.ceil(g.split * g.sweep_time / 1e-3) * 1e-3, abs=1.5e-3)
    assert t_flight - t_stance == pytest.approx(g.sweep_time, abs=1.5e-3)
    target = np.array([x[0] for _, x, s in rows if s in ("stance_1", "stance_2")])
    assert np.all(np.diff(target) > 0) and np.diff(target).max() <= g.speed_1 * 1e-3 * (1 + 1e-9)


class Recorder:
    """A pronk hook that records its calls and moves every target by ``shift``."""

    def __init__(self, shift=0.0):
        self.calls, self.shift = [], shift

    def sense(self, sensors, schedule):
        self.calls.append(("sense", sensors.time, schedule.start_time))

    def adjust(self, servo, phase):
        self.calls.append(("adjust", tuple(np.flatnonzero(servo.legs)), phase))
        servo.target += self.shift

    def duty(self, duty, sensors, stance):
        self.calls.append(("duty", tuple(np.flatnonzero(stance))))
        return duty * 0.5

    def reads(self):
        return {}


def test_the_pitch_hook_is_called_at_its_three_points_with_each_groups_phase():
    hook = Recorder(shift=0.01)
    ctl = PronkController(P, start_time=0.0, pitch=hook)
    plain = PronkController(P, start_time=0.0)
    sensors = Sensors(bus_voltage=24.0, leg_angle=np.full(6, 0.02))
    for k in range(450):                     # stand, crouch (0.4 s), into stance_1
        sensors.time = k * 1e-3
        duty = ctl.step(sensors)
        plain_duty = plain.step(sensors)
    assert hook.calls[-4:] == [("sense", sensors.time, 0.0), ("adjust", tuple(np.flatnonzero(FRONT_FOUR)), "stance"),
                               ("adjust", tuple(np.flatnonzero(BACK_TWO)), "stance"), ("duty", tuple(range(6)))]
    assert hook.calls[1] == ("adjust", tuple(np.flatnonzero(FRONT_FOUR)), "crouch")      # the first step's phase
    np.testing.assert_allclose(ctl.target, plain.target + 0.01)
    servo = PDServo(ctl.kp, ctl.kd, back_emf=P.motor.back_emf_constant)
    np.testing.assert_array_equal(duty, 0.5 * servo(sensors.leg_angle, sensors.leg_speed, ctl.target, ctl.speed, 24.0))
    assert not np.array_equal(duty, plain_duty)


def test_the_room_circuit_steers_from_just_before_its_start():
    """Under a rest, the clock can read start - 5.6e-17 s, whose remainder is the whole cycle: not a 5th quarter."""
    ctl = RoomCircuit(P)
    ctl.step(Sensors(time=1.2 - 1.0, bus_voltage=24.0))       # 0.19999999999999996 s
    assert ctl.turn == -0.15                                    # the last quarter's left turn
