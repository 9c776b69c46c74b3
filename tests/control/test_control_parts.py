"""The controllers' shared parts: leg masks, servo groups, touchdown sensing, schedule, rest first."""

import numpy as np
import pytest

from rhex.control import HoldPosture, RestThenMove, Schedule
from rhex.control.interface import Controller, Sensors
from rhex.control.legs import (ALL_LEGS, BACK_TWO, FRONT_FOUR, FRONT_PAIR, LEFT_SIDE, MIDDLE_PAIR, REAR_PAIR,
                               RIGHT_SIDE, SIDE_SIGN, TRIPOD_A, TRIPOD_B, legs, per_leg)
from rhex.control.pd import PDServo, servo_duty
from rhex.control.touchdown import TOUCHDOWN, TouchdownDetector, TouchdownSensing, TouchdownSettings
from rhex.params import RobotParams

P = RobotParams()


def numbers(mask):
    return (np.flatnonzero(mask) + 1).tolist()


def test_leg_groups_are_the_thesis_legs_and_read_only():
    assert numbers(FRONT_FOUR) == [1, 2, 4, 5] and numbers(BACK_TWO) == [3, 6]             # §4.6, Table 7
    assert numbers(FRONT_PAIR) == [1, 4] and numbers(MIDDLE_PAIR) == [2, 5] and numbers(REAR_PAIR) == [3, 6]
    assert numbers(TRIPOD_A) == [1, 3, 5] and numbers(TRIPOD_B) == [2, 4, 6]                 # §1.3
    assert numbers(LEFT_SIDE) == [1, 2, 3] and numbers(RIGHT_SIDE) == [4, 5, 6]
    assert SIDE_SIGN.tolist() == [1, 1, 1, -1, -1, -1]
    for a, b in ((FRONT_FOUR, BACK_TWO), (TRIPOD_A, TRIPOD_B), (LEFT_SIDE, RIGHT_SIDE)):
        assert not (a & b).any() and np.array_equal(a | b, ALL_LEGS)
    with pytest.raises(ValueError):
        FRONT_FOUR[0] = False
    assert numbers(legs(6, 1)) == [1, 6]
    assert per_leg().shape == (6,) and per_leg(4, np.nan).shape == (4, 6)


def test_the_compiled_servo_of_a_batch_is_the_pd_servo_of_each_robot_alone():
    rng = np.random.default_rng(3)
    angle, speed, target, target_speed = (rng.normal(0.0, 0.5, (4, 6)) for _ in range(4))
    kp, kd = rng.uniform(0, 6, (4, 6)), rng.uniform(0, 0.1, (4, 6))
    bus = np.array([24.0, 22.0, 0.5, 26.0])                      # 0.5 V: the feed-forward's floor of 1 V
    duty = np.zeros((4, 6))
    servo_duty(np.arange(4), angle, speed, bus, target, target_speed, kp, kd, 0.5, duty)
    assert np.abs(duty).max() == 1.0                               # some saturate
    for r in range(4):
        alone = PDServo(kp[r], kd[r], back_emf=0.5)(angle[r], speed[r], target[r], target_speed[r], bus[r])
        assert np.array_equal(duty[r], alone)


def test_touchdown_detectors_take_a_robot_axis_and_liftoff_blanks_every_robot():
    rng = np.random.default_rng(1)
    stream = np.abs(rng.normal(0.5, 1.5, (300, 3, 6)))
    batch = TouchdownDetector(TouchdownSettings(), 1e-3, robots=3)
    singles = [TouchdownDetector(TouchdownSettings(), 1e-3) for _ in range(3)]
    for k, current in enumerate(stream):
        if k % 100 == 0:
            batch.liftoff(FRONT_FOUR)
            for d in singles:
                d.liftoff(FRONT_FOUR)
        fired = batch.update(current)
        for r, d in enumerate(singles):
            assert np.array_equal(fired[r], d.update(current[r]))
    assert np.array_equal(batch.state, np.array([d.state for d in singles]))
    with pytest.raises(ValueError, match="shape"):
        batch.update(np.zeros(6))


def test_touchdown_sensing_estimates_the_current_and_keeps_the_first_touchdown():
    sensing = TouchdownSensing(P, TouchdownSettings())
    sensors = Sensors(bus_voltage=24.0)
    first = None
    for k in range(10):
        sensors.time = k * 1e-3
        sensors.duty = np.where(FRONT_PAIR, 0.5, 0.0)          # ~8 A at stall (Eq. 10) on legs 1, 4
        fired = sensing.update(sensors)
        if fired.any() and first is None:
            first = sensors.time
    assert first == pytest.approx(1e-3)                          # two samples above the threshold
    assert np.array_equal(np.isnan(sensing.first), ~FRONT_PAIR) and np.all(sensing.first[FRONT_PAIR] == first)
    assert np.all(sensing.detector.state[FRONT_PAIR] == TOUCHDOWN)
    sensing.liftoff(FRONT_PAIR)
    assert not np.any(sensing.detector.state[FRONT_PAIR] == TOUCHDOWN)


def test_schedule():
    s = Schedule(start_time=0.5, stop_time=2.0)
    assert [s.started(t) for t in (0.4, 0.5)] == [False, True]
    assert [s.stopping(t) for t in (1.9, 2.0)] == [False, True]
    assert [s.moving(t) for t in (0.4, 1.0, 2.5)] == [False, True, False]
    assert not Schedule(0.2).stopping(1e9)


class Clock(Controller):
    name = "clock"
    state_names = ("a", "b")

    def __init__(self):
        super().__init__()
        self.resets, self.times = [], []

    def reset(self, sensors):
        self.resets.append(sensors.time)

    def step(self, sensors):
        self.times.append(sensors.time)
        self.leg_state[:] = 1
        return np.full(6, 0.25)


def test_rest_then_move_holds_straight_then_runs_the_controller_on_its_own_clock():
    inner = Clock()
    ctl = RestThenMove(inner, 0.003)
    sensors = Sensors(leg_angle=np.full(6, 0.1), bus_voltage=24.0)
    duties = []
    for k in range(6):
        sensors.time = k * 1e-3
        duties.append(ctl.step(sensors))
    assert np.array_equal(duties[0], HoldPosture().step(sensors)) and np.all(duties[3] == 0.25)
    assert inner.resets == [0.0] and inner.times == pytest.approx([0.0, 1e-3, 2e-3])
    assert ctl.name == "clock" and ctl.state_names == ("a", "b") and np.all(ctl.leg_state == 1)
    assert sensors.time == 5e-3                                   # the runner's readings are not changed
