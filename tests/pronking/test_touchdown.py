"""The touchdown detector against synthetic current streams (§4.5, Fig. 36)."""

import re

import numpy as np
import pytest

from rhex.control.pronk import PronkController, ServoGains
from rhex.control.touchdown import ARMED, TOUCHDOWN, TouchdownDetector, TouchdownSettings
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.params import RobotParams

DT = 1e-3


def feed(stream, settings=TouchdownSettings()):
    det = TouchdownDetector(settings, DT, n_legs=1)
    det.liftoff(np.array([True]))
    fired = [bool(det.update(np.array([i]))[0]) for i in stream]
    return det, fired


def test_fires_on_a_touchdown_current_step_after_settling():
    # 60 ms of quiet flight, then the ground loads the leg: a 5 A step
    stream = [0.2] * 60 + [5.0] * 10
    det, fired = feed(stream)
    first = fired.index(True)
    assert first == 60 + TouchdownSettings().samples - 1          # latency = the confirmation samples
    assert det.state[0] == TOUCHDOWN


def test_ignores_the_retraction_transient():
    """A retraction draws 10 A for 40 ms and rings down: no touchdown, and the detector ends armed."""
    t = np.arange(120) * DT
    transient = 10.0 * np.exp(-t / 0.02) * np.cos(2 * np.pi * 25 * t)
    det, fired = feed(transient)
    assert not any(fired) and det.state[0] == ARMED


def test_single_spike_does_not_fire():
    stream = [0.1] * 50 + [6.0] + [0.1] * 20
    _, fired = feed(stream)
    assert not any(fired)


def test_estimated_current_is_eq10():
    p = RobotParams()
    est = MotorCurrentEstimator(p)
    d, v, w = 0.5, 24.0, 3.0
    expected = (d * v - w * p.motor.gear_ratio / 61.26) / (1.33 + d * d * 0.45)     # Eq. 10, Table 1
    assert np.isclose(est(np.array([d]), v, np.array([w]))[0], expected)


@pytest.mark.parametrize("settings, message", [
    (TouchdownSettings(samples=0), "samples = 0 is out of range; allowed: whole number >= 1"),
    (TouchdownSettings(low_current=3.0), "low_current = 3 A must be below high_current = 2 A"),
    (TouchdownSettings(blanking_time=float("nan")), "blanking_time = nan is not a finite number"),
    (ServoGains(crouch_time=0.0), "crouch_time = 0 s is out of range; allowed: number > 0 s"),
    (ServoGains(stance_kp=float("nan")), "stance_kp = nan is not a finite number"),
    (ServoGains(flight_kd=-0.1), "flight_kd = -0.1 s/rad is out of range; allowed: number >= 0 s/rad")])
def test_bad_detector_settings_and_servo_gains_are_refused_with_what_is_allowed(settings, message):
    with pytest.raises(InputError, match=re.escape(message)):
        settings.validate()
    named = re.escape(message.split(" = ")[0])   # and by the controller that would use them, which names the group
    with pytest.raises(InputError, match=rf"(gains|touchdown)\.{named} = "):
        PronkController(RobotParams(), **({"gains": settings} if isinstance(settings, ServoGains) else {"touchdown": settings}))
