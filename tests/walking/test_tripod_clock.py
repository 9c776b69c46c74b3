"""The Buehler clock of the tripod walk (§1.3, Fig. 3): its shape, the anti-phase tripods, and the gait checks."""

import math

import numpy as np
import pytest

from rhex.control.interface import Sensors
from rhex.control.tripod import RHEXLIB_GAIT, STATES, TRIPOD_A, TripodGait, TripodWalk
from rhex.errors import InputError
from rhex.params import RobotParams

P = RobotParams()
RATED = P.motor.max_hip_speed   # 31.76 rad/s, Table 9


def test_clock_passes_the_corners_of_fig3_and_turns_one_whole_turn_per_cycle():
    g = RHEXLIB_GAIT
    x1, x2 = (1 - g.duty) / 2, (1 + g.duty) / 2
    phases = np.array([0.0, x1, 0.5, x2, 1.0, 1.5])
    expected = [g.offset - math.pi, g.offset - g.sweep / 2, g.offset, g.offset + g.sweep / 2, g.offset + math.pi,
                g.offset + 2 * math.pi]
    np.testing.assert_allclose(g.angle(phases), expected, atol=1e-12)
    clock = np.linspace(0.0, 3.0, 30001)
    theta = g.angle(clock)
    assert np.all(np.diff(theta) > 0)                                   # legs only ever turn forwards
    assert np.max(np.abs(np.diff(theta))) < 2 * math.pi * 1e-3          # continuous: no wrap-around jumps
    slope = np.gradient(theta, clock * g.period)
    p = clock % 1.0
    inside = (np.abs(p - x1) > 1e-3) & (np.abs(p - x2) > 1e-3)           # away from the corners
    np.testing.assert_allclose(slope[inside], g.speed(clock)[inside], rtol=1e-6)
    assert g.recirculation_speed == pytest.approx((2 * math.pi - g.sweep) / ((1 - g.duty) * g.period))
    assert g.recirculation_speed < RATED                                # RHexLib's walk fits the rated hip speed


def drive(controller, t_end, period=1e-3):
    """Run the controller open loop on perfect readings of its own targets (no MuJoCo), logging targets."""
    sensors = Sensors(bus_voltage=24.0)
    times, targets, states = [], [], []
    for k in range(int(round(t_end / period))):
        sensors.time = k * period
        if k == 0:
            controller.reset(sensors)
        controller.step(sensors)
        sensors.leg_angle = controller.target.copy()
        sensors.leg_speed = controller.target_speed.copy()
        times.append(sensors.time)
        targets.append(controller.target.copy())
        states.append(STATES[controller.leg_state[0]])
    return np.array(times), np.array(targets), states


def test_tripods_are_in_anti_phase_and_start_and_stop_at_straight_down():
    g = RHEXLIB_GAIT
    ctl = TripodWalk(P, g, start_time=0.1, stop_time=2.0)
    t, target, states = drive(ctl, 3.0)
    walking = np.array([s == "walk" for s in states])
    # within a tripod the three legs share one target; tripod 4-6-2 runs half a cycle behind tripod 1-3-5
    assert np.ptp(target[:, TRIPOD_A], axis=1).max() == 0 and np.ptp(target[:, ~TRIPOD_A], axis=1).max() == 0
    half = int(round(g.period / 2 / 1e-3))
    k = np.flatnonzero(walking)[half:]
    np.testing.assert_allclose(target[k, 1], target[k - half, 0], atol=1e-9)
    assert np.all(np.diff(target[walking][:, 0]) > 0)
    # the sequence of Fig. 3's walk: stand, lift a tripod, walk, lower it, stand (legs straight down again)
    assert [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]] == ["stand", "lift", "walk", "lower", "stand"]
    first_lower = states.index("lower")
    assert 2.0 <= t[first_lower] <= 2.0 + g.period / 2 + 1e-3          # the stop waits for the next half cycle
    final = target[-1]
    np.testing.assert_allclose(final / (2 * math.pi), np.round(final / (2 * math.pi)), atol=1e-9)
    assert np.all(final >= 2 * math.pi * 3)                             # it walked a few forward turns first


@pytest.mark.parametrize("gait, words", [
    (TripodGait(0.53, 0.0, 0.7, 0.0), ["duty", "> 0 and < 1"]),
    (TripodGait(0.53, 1.0, 0.7, 0.0), ["duty", "> 0 and < 1"]),
    (TripodGait(0.0, 0.6, 0.7, 0.0), ["period", "> 0 s"]),
    (TripodGait(-1.0, 0.6, 0.7, 0.0), ["period", "> 0 s"]),
    (TripodGait(0.15, 0.6, 0.7, 0.0), ["period", ">= 0.1978 s", "31.76 rad/s"]),           # 2*pi / 31.76
    (TripodGait(0.4, 0.7, math.radians(40), 0.0), ["sweep", "recirculation", "rad/s", "allowed at a period of 0.4 s"]),
    (TripodGait(2.0, 0.6, math.radians(180), 0.0), ["sweep", f"< {math.pi:g} rad"]),
    (TripodGait(0.53, 0.6, math.radians(40), math.radians(75)), ["offset", f"|offset| < {math.radians(70):g} rad"]),
    (TripodGait(0.53, float("nan"), 0.7, 0.0), ["duty", "finite"]),
])
def test_gaits_the_legs_cannot_follow_are_refused_with_the_allowed_range(gait, words):
    with pytest.raises(InputError) as err:
        TripodWalk(P, gait)
    assert all(w in str(err.value) for w in words), str(err.value)


def test_allowed_sweep_range_is_the_rated_recirculation_speed():
    """At 0.4 s and duty 0.7 the recirculation must turn 2*pi - sweep in 0.12 s at <= 31.76 rad/s: sweep >= 141.6 deg."""
    low = 2 * math.pi - RATED * 0.3 * 0.4
    with pytest.raises(InputError, match=f"{low:g} rad to"):
        TripodGait(0.4, 0.7, low - 1e-3, 0.0).check_speed(RATED)
    TripodGait(0.4, 0.7, low + 1e-3, 0.0).check_speed(RATED)
