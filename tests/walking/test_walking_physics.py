"""The tripod walk in the 3D model (§1.3, Fig. 3): speed, attitude, tripod phasing, duty factor, stability, stop.

§1.3's contact geometry (toes meeting the floor where their reach does) is a radial leg's: these tests walk on
the default radial legs. On the four-bar pronking legs (``--legs four-bar``), whose spring axis is tilted 34 deg,
a toe swept back past the friction cone's edge slides and unloads early: the measured duty factor drops to
0.45-0.54 against RHexLib's 0.62 and the walk is not statically stable."""

import math

import numpy as np
import pytest

from rhex.control.tripod import STATES, TRIPOD_A
from rhex.experiments.walking import THESIS_SPEED_MPS, WalkSettings, walk
from rhex.params import RobotParams

P = RobotParams()
# RHexLib's period, duty and sweep with the stance centred under the hips (offset 0).
CENTRED = WalkSettings(offset=0.0, duration=10.0)
TRIPOD_1 = np.flatnonzero(TRIPOD_A)      # legs 1, 3, 5
TRIPOD_2 = np.flatnonzero(~TRIPOD_A)     # legs 2, 4, 6


@pytest.fixture(scope="module")
def rhexlib():
    run = walk(P, WalkSettings(duration=10.0))      # RHexLib's walk
    return run.summary, run.log


@pytest.fixture(scope="module")
def centred():
    run = walk(P, CENTRED)
    return run.summary, run.log


def test_ten_second_rhexlib_walk_speed_roll_and_pitch(rhexlib):
    """The legs drive the robot at least at 90 % of rigid legs rolling without slip (0.287 m/s) and below §1.4's
    0.7 m/s top walking speed. Roll: the middle leg of the supporting tripod carries half the weight and the
    other two a quarter each (moments about the body axis), 10 mm of extra spring compression across the
    0.26 m track, +-2.3 deg statically; 6 deg leaves room for the dynamic swing. Pitch: front and rear hips
    share the weight equally, so only dynamics pitch the body; 4 deg."""
    summary, log = rhexlib
    assert log.complete and not summary["failure"]
    assert summary["cycles"] >= 15
    assert 0.9 * summary["kinematic_speed_mps"] <= summary["speed_mps"] < THESIS_SPEED_MPS
    assert max(abs(summary["roll_deg"]["min"]), abs(summary["roll_deg"]["max"])) < 6.0
    assert max(abs(summary["pitch_deg"]["min"]), abs(summary["pitch_deg"]["max"])) < 4.0
    # left/right symmetric: the heading holds within 2 deg, and the sideways drift is no more than a heading
    # that far off allows over the distance walked (measured 0.05 m over 3.6 m: the start-up leaves it ~0.8 deg off)
    distance = summary["speed_mps"] * summary["window_s"]
    assert abs(summary["yaw_drift_deg"]) < 2.0
    assert abs(summary["lateral_drift_m"]) < distance * np.tan(np.radians(2.0))
    assert 50.0 < summary["power_w"] < 200.0
    assert summary["specific_resistance"] > 1.0


def test_tripods_touch_down_together_and_half_a_cycle_apart(centred):
    """Legs 1, 3, 5 and 4, 6, 2 each touch down within 0.03 cycle (16 ms) of their clock's touchdown: the toe
    meets the floor in the last few degrees of the 1600 deg/s recirculation, where the hip's +-1.5 cm bounce
    moves the meeting angle by a few degrees, i.e. a few ms. So the tripods are half a cycle apart."""
    summary, _ = centred
    measured = np.array(summary["touchdown_phase"]["measured"])
    commanded = np.array(summary["touchdown_phase"]["commanded"])
    circular = np.abs((measured - commanded + 0.5) % 1.0 - 0.5)
    assert np.all(circular < 0.03), measured
    lag = (measured[TRIPOD_2].mean() - measured[TRIPOD_1].mean()) % 1.0
    assert lag == pytest.approx(0.5, abs=0.03)


def test_legs_in_stance_together_are_the_tripods(centred):
    summary, log = centred
    groups = summary["stance_groups"]
    assert {tuple(g["legs"]) for g in groups[:2]} == {(1, 3, 5), (2, 4, 6)}
    assert groups[0]["fraction"] + groups[1]["fraction"] > 0.6
    contact = log.contact()[int(2.0 / log.period):]
    for tripod in (TRIPOD_1, TRIPOD_2):
        agree = (contact[:, tripod] == contact[:, tripod[:1]]).all(axis=1).mean()
        assert agree > 0.85, tripod + 1
    # legs of different tripods are down together only in the overlaps: 2 * (duty - 0.5) of the cycle, plus slack
    across = (contact[:, 0] & contact[:, 3]).mean()
    assert across < 2 * (CENTRED.duty - 0.5) + 0.1


def test_measured_duty_factor_follows_the_commanded_one(centred):
    """Contact starts and ends where the toe's reach meets the floor, not at the clock's +-20 deg corners. Where
    that happens in the fast recirculation (1600 deg/s) it shifts the duty by < 0.01; where it happens in the
    slow stance sweep (121 deg/s) each degree is 8 ms, 0.016 of the cycle. Over a cycle the hips bounce +-1.5 cm,
    which moves the floor-meeting angle by up to ~4 deg: 0.065 per leg. On average over the six legs the
    contact may not be shifted by more than 2.5 deg of stance (0.04): the clock's stance is what carries the
    robot."""
    summary, _ = centred
    measured = np.array(summary["duty_factor"]["measured"])
    assert summary["duty_factor"]["commanded"] == CENTRED.duty
    assert np.all(np.abs(measured - CENTRED.duty) < 0.065), measured
    assert abs(measured.mean() - CENTRED.duty) < 0.04
    np.testing.assert_allclose(measured[:3], measured[3:], atol=0.01)       # left and right mirror each other


def test_overlapping_stances_are_statically_stable_and_a_gap_between_them_is_not(centred):
    """§1.3/§1.4: with overlapping tripod stances (duty > 0.5) the walk is statically stable; at duty 0.45 the
    clock leaves a gap of 5 % of the cycle (18 ms) at each handover, more than the toes' early touchdown in the
    last degrees of the recirculation fills, and fewer than three legs carry the robot for a moment."""
    summary, _ = centred
    assert summary["statically_stable"] and summary["min_legs_supporting"] >= 3
    assert summary["min_support_margin_m"] > 0.03
    gap = walk(P, WalkSettings(period=0.37, duty=0.45, sweep=math.radians(40), offset=0.0, duration=4.0)).summary
    assert not gap["statically_stable"] and gap["min_legs_supporting"] < 3


def test_walk_stops_back_to_standing_with_legs_down():
    log = walk(P, WalkSettings(duration=5.0, stop=3.0)).log
    states = [STATES[s] for s in log.leg_state[: log.n, 0]]
    assert [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]] == ["stand", "lift", "walk", "lower", "stand"]
    hips = log.leg_hip_angle
    turns = hips[-1] / (2 * math.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=math.radians(2) / (2 * math.pi))    # straight down
    assert np.all(np.round(turns) >= 4)                                                       # after walking
    pose = log.body_pose()
    standing = log.robot.standing_height()
    assert pose["z_m"][-1] == pytest.approx(standing, abs=3e-3)
    assert abs(pose["vx_mps"][-200:]).max() < 0.01 and pose["x_m"][-1] > 0.6
    assert log.contact()[-200:].all()
