"""The pronking controller on the sagittal model: it hops without falling, stops back to standing,
and refuses bad gait parameters."""

import json
import math

import numpy as np
import pytest

from rhex.control.interface import Sensors
from rhex.control.pronk import STATES, PronkController, ServoGains
from rhex.experiments.drop_test import DropSettings, drop_test
from rhex.experiments.pronk import SETTLE_S
from rhex.experiments.gait import STUB_WHY, Hops, StartUp, retraction_clearance, toe_stubs
from rhex.experiments.speed_trials import SpeedTrials, SpeedTrialSettings, speed_trials, trial_statistics
from rhex.experiments.stance_energy import stance_energy
from rhex.experiments.surfaces import SurfaceSettings, surface_row
from rhex.experiments.touchdown_eval import touchdown_performance
from rhex.model import slip
from rhex.params import LEG_SETS, RobotParams
from rhex.simulation import Simulation

P = RobotParams().with_overrides(LEG_SETS["four-bar"])   # RHex pronks on its four-bar legs (ch. 6)


def test_ten_seconds_of_pronking_stay_upright_and_stop_standing():
    log = Simulation(P, "sagittal").run(PronkController(P, stop_time=9.0), 11.0)   # 2 s to settle: the legs' damping
    assert log.complete                                                               # ratio is 0.027
    pose = log.body_pose()
    assert np.degrees(np.abs(pose["pitch_rad"])).max() < 15.0            # no nose dive or flip
    assert log.body_clearance().min() > 0.0                              # the body never touches the floor
    assert pose["x_m"][9000] - pose["x_m"][1000] > 8 * 0.3               # it moves forwards
    speed = (pose["x_m"][9000] - pose["x_m"][5000]) / 4.0                 # settled (it starts from standing)
    assert speed == pytest.approx(0.97, rel=0.2)                         # Table 6's 0.97 m/s +- 20 %; measured 0.99
    hops = Hops.of(log, 1.0)
    assert len(hops.flight) > 20                                         # it leaves the ground, repeatedly
    # pronking, before the stop, toes stub only in the start-up from standing (measured: 3, at 0.77-1.38 s;
    # it ends at 1.5 s), none in the steady gait
    startup = StartUp.of(log, 0.2, cap=SETTLE_S, end=9.0)
    stubs = [k * log.period for k in toe_stubs(log) if k * log.period < 9.0]
    assert startup.settled and all(t < startup.end for t in stubs)
    assert np.all(log.leg_state[-1] == STATES.index("stand"))            # and ends standing
    assert np.all(np.abs(log.qpos[-1, log.robot.hip_qpos]) < np.radians(3))
    # at rest on its springs: over the last 0.2 s the body sits at its standing height (the leg length less
    # the toe's static rise, 5.7 mm * cos(tilt) = 4.7 mm), its fore-aft rocking has died down to below 0.06 m/s
    # and every toe is on the floor
    standing = log.robot.standing_height()
    assert np.abs(pose["z_m"][-200:] - standing).max() < 2e-3
    assert np.abs(pose["vx_mps"][-200:]).max() < 0.06
    assert log.contact()[-200:].all()


def test_retraction_clearance_covers_the_ground_travelled():
    """A toe stands still on the ground in stance, so each leg's path over the ground spans the distance the body
    travelled, less at most the toe's reach about the body at the two ends; the front toes slide little (measured
    +2.7 %). The fractions below 1 and 2 cm nest, and the rear toes pass under their hips lowest (measured 12 mm,
    against 32 and 52 mm: the body pitches nose up as they retract). Stride by stride the clearance follows the
    pitch by the hips' lever arm, half the body's length: a degree more nose down lifts the rear hips and lowers the
    front ones by 0.2 m x 1 deg = 3.5 mm (measured +4.6 and -3.2 mm, correlations +0.89 and -0.85), and leaves the
    middle ones, over the body's centre, where they were (+0.3 mm, +0.16)."""
    log = Simulation(P, "sagittal").run(PronkController(P), 8.0)
    k0 = 3000
    travelled = log.travelled(k0, log.n)
    reach = P.leg.length + P.body.length / 2                             # a toe's farthest from the body's centre
    found = retraction_clearance(log, k0)
    assert list(found) == ["front", "middle", "rear"]
    for leg in found.values():
        assert travelled - 2 * reach <= leg["ground_m"]
        assert 0.0 <= leg["below_1cm"] <= leg["below_2cm"] <= 1.0
        assert leg["passes"] >= 15                                       # one a stride, ~4 a second for 5 s
    assert found["front"]["ground_m"] < 1.1 * travelled
    assert found["rear"]["under_hip_m"] < found["middle"]["under_hip_m"] < found["front"]["under_hip_m"]
    lever = P.body.length / 2 * math.radians(1.0)                       # m per degree at the end hips
    for position, sign in (("front", -1), ("rear", 1)):
        assert sign * found[position]["pitch_correlation"] > 0.7
        assert found[position]["clearance_per_deg_m"] == pytest.approx(sign * lever, rel=0.4)
    assert abs(found["middle"]["pitch_correlation"]) < 0.4 and abs(found["middle"]["clearance_per_deg_m"]) < lever / 4


@pytest.mark.parametrize("gait, words", [
    ("front.sweep_time=-0.1", ["sweep_time"]),
    ("back.split=1.5", ["--gait back.split = 1.5 is out of range", ">= 0 and <= 1"]),
    ("front.touchdown_angle=80", ["touchdown_angle", "45 deg"]),
    ("front.speed_3=100", ["speed_3", "KEY one of", "front.speed_2"]),
    ("middle.split=0.5", ["middle.split", "KEY one of", "back.split"]),
    ("front.split=half", ["--gait front.split must be a number", "'half'"]),
])
def test_bad_gait_parameters_exit_2_with_one_message_and_write_nothing(refused, tmp_path, gait, words):
    out = tmp_path / "never"
    refused(["pronk", "--gait", gait, "--out", out], words, out)


def test_speed_trials_json(run, tmp_path):
    status, stdout, _ = run("speed-trials", "--runs", 2, "--timeout", 10, "--json", "--out", tmp_path)
    assert status == 0
    r = json.loads(stdout)
    assert r["runs"] == 2 == len(r["trials"])
    standby = 6 * P.drive.quiescent_current * 24.0 + P.battery.electronics_power
    timed = [t for t in r["trials"] if "elapsed_s" in t]
    assert timed, "no run crossed both lines"
    summary = r["all_timed_runs"]                                        # the statistics are of these trials
    assert summary["runs"] == summary["speed_mps"]["n"] == len(timed)
    assert summary["speed_mps"]["mean"] == pytest.approx(np.mean([t["speed_mps"] for t in timed]), rel=1e-12)
    top = r["slip_model"]["top_speed_mps"]["model"]                      # Eq. 22 at 25 deg
    for t in timed:
        assert 0.2 < t["speed_mps"] < top                                # moving, and below the SLIP top speed
        assert t["power_w"] > standby                                    # the legs draw power on top of the standby
        assert 40 < t["stance_time_ms"] < 250                            # spring-mass stances, not a skid
    for t in r["trials"]:
        if "specific_resistance" in t:                                   # ε = P / (m g v) (§4.8), from the trial's own P, v
            assert t["specific_resistance"] == pytest.approx(
                t["power_w"] / (P.total_mass * P.sim.gravity * t["speed_mps"]), rel=1e-9)


def test_surfaces_list_each_kind_of_failure_once():
    """A floor's failures are listed by kind (what failed, not when), from each run's kind: two stubs at
    different times are one kind; a run that stalls (here: a 3 s timeout, short of the second line) has the
    stall as its kind."""
    stall = speed_trials(P, SpeedTrialSettings(runs=1, timeout=3.0))
    assert stall.failure_kinds == [stall.trials[0]["failure"]] and stall.failure_kinds[0].startswith("stall")
    rows = [{"run": i + 1, "success": not why, "failure": why, "startup_failure": "", "start_s": 0.2}
            for i, why in enumerate([f"{STUB_WHY} at t = 3.100 s", f"{STUB_WHY} at t = 4.200 s", ""])]
    trials = SpeedTrials(rows, [STUB_WHY, STUB_WHY, ""], trial_statistics(rows), {}, SurfaceSettings(runs=3), 0)
    row = surface_row("carpet", trials)
    assert row["failures"] == [STUB_WHY]
    assert (row["runs"], row["successes"], row["timed_runs"]) == (3, 1, 0) and row["success_rate"] == pytest.approx(1 / 3)


def test_touchdown_detection_against_true_contact():
    """The detector fires after the toes touch (never before: no false touchdowns), within the stance
    (95 % of detections before Eq. 20's spring-mass stance time, half of them in its first fifth), and
    seldom misses one (a group landing while its legs still retract, their detectors blanked)."""
    log = Simulation(P, "sagittal").run(PronkController(P), 8.0)
    perf = touchdown_performance(log)
    stance_ms = slip.stance_time(P.total_mass, 6 * P.leg.stiffness) * 1e3          # Eq. 20: 84 ms
    assert perf["detections"] > 20
    assert perf["false_per_100_hops"] == 0.0
    # Fewer than one landing in five: measured 16.1 (5 of 31 hops, 2 of them in the start-up). It was 8.8 before
    # the springs had end stops: a toe stopped at full extension no longer bounces off the floor on its own, the
    # dragging rear legs stay down 12 ms longer, leave later in their sweep, and a short flight ends before
    # their retraction does.
    assert perf["missed_per_100_hops"] < 20.0
    assert 0.0 < perf["latency_ms"]["median"] < stance_ms / 5                           # measured 14 ms
    assert perf["latency_ms"]["median"] <= perf["latency_ms"]["p95"] < stance_ms        # measured 76.5 ms


@pytest.mark.parametrize("legs, low, high", [("radial", 82.0, 94.0),                  # Table 8's range
                                             ("four-bar", 0.9 * 85.1, 1.1 * 85.1)])     # Table 8's mean +- 10 %
def test_drop_test_under_the_pronking_stance_controller_stays_near_table8(legs, low, high):
    """Landing from a drop, the controller detects touchdown and protracts; the stance stays spring-mass-like.
    Radial legs: within Table 8's 82-94 ms (measured 82.0-87.8 ms over ten drops). Four-bar legs: their tilted
    springs slide the toes as they unload and end the stance sooner, 78-84 ms; the issue's +-10 % band."""
    result = drop_test(RobotParams().with_overrides(LEG_SETS[legs]), DropSettings(drops=3, controller="pronk"))
    stance = np.array(result.stance_time_ms["per_drop"])
    assert np.all((stance >= low) & (stance <= high)), stance
    assert result.settings["controller"] == "pronk"


def test_stance_energy_balance_creates_no_energy():
    """Per stance, the hips' work minus the legs' damping can only exceed the robot's energy gain by what
    contacts, stops and friction dissipate: that remainder is never negative (beyond the integrator's drift)."""
    log = Simulation(P, "sagittal").run(PronkController(P), 6.0)
    balance = stance_energy(log, start=1.5)
    assert balance["stances"] > 10
    assert balance["damping_loss_j"]["mean"] > 0.5                         # the legs' dampers do take energy
    assert balance["other_losses_j"]["mean"] > -0.05
    assert balance["touchdown_vertical_speed_mps"]["mean"] < 0 < balance["liftoff_vertical_speed_mps"]["mean"]


def test_integer_gains_keep_their_fractional_phases():
    """ServoGains given as whole numbers still switch to a phase's fractional gains (the per-leg gain arrays
    are float: integer arrays used to truncate every kd to 0)."""
    ctl = PronkController(P, gains=ServoGains(stance_kp=4, stance_kd=0, flight_kp=4, flight_kd=0.06), airborne=True)
    sensors = Sensors()
    sensors.bus_voltage = 24.0
    ctl.reset(sensors)
    ctl.step(sensors)                                    # airborne: both groups in flight
    assert np.all(ctl.kd == 0.06) and np.all(ctl.kp == 4.0)
