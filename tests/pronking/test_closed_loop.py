"""The closed-loop pronk (rhex.control.closed_loop): what its feedback does to the physics, its estimates
against the truth, its batch against single runs, and its input checks."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rhex.cli.main import main
from rhex.control import HoldPosture
from rhex.control.closed_loop import (BACK_SWEEP, BACK_TRIM, FAST_BACK, FAST_BACK_TRIM, FAST_CALIBRATION, FAST_FRONT, FAST_GAINS,
                                      FAST_SCALE_RANGE, GRIPPY_LANDING, MAX_STEER, PITCH_RATE_GAIN, SCALE_RANGE,
                                      SLIP_AFTER,
                                      SLIP_PITCH_RATE_GAIN, SPEED_CALIBRATION,
                                      SPEED_SCHEDULE, ClosedLoopPronk, ClosedLoopSettings, _calibrated_rates, _stride_feedback,
                                      _turn_attitude, scheduled_gait)
from rhex.control.pronk import STATES, TABLE7_BACK, TABLE7_FRONT, GaitParams, PronkController, ServoGains
from rhex.errors import InputError
from rhex.estimation.calibration_file import robot_calibration
from rhex.estimation.gyro_interface import GyroInterface
from rhex.experiments.gait import Hops, StartUp, toe_stubs
from rhex.experiments.pronk import SETTLE_S, PronkSettings, pronk
from rhex.experiments.robustness import CASES, case_outcomes, case_row
from rhex.experiments.speed_trials import TrialSettings, trial_start
from rhex.params import load_params, on_leg_set
from rhex.sensing.accelerometer import accelerometer_preset
from rhex.sensing.gyro import gyro_preset
from rhex.simulation import Run, Simulation, fitted_sensors, run_batch
from rhex.simulation.kicks import Kick

GYRO = gyro_preset("vg941-3d")
FOUR_BAR = on_leg_set(load_params(), "four-bar")


def _mean_speed(log, last: float) -> float:
    x, n, k = log.forward_position, log.n, int(round(last / log.period))
    return float(x[n - 1] - x[n - 1 - k]) / last


def test_on_tile_the_open_loop_stands_waiting_for_a_touchdown_and_the_flight_timeout_pronks_on():
    """Tile's soft landings do not lift the estimated current over the detector's threshold: the open-loop
    machine stays in flight with every toe on the ground and the robot stops; the closed loop ends such a
    flight after its timeout and keeps pronking."""
    p = FOUR_BAR.with_overrides({"ground.surface": "tile"})
    start, initial = trial_start(TrialSettings(), 0, 0, "sagittal")
    runs = [Run(c, 8.0, initial, seed=0, gyro=GYRO) for c in (PronkController(p, start_time=start + 1.0),
                                                              ClosedLoopPronk(p, start_time=start + 1.0))]
    stuck, pronking = run_batch(p, "sagittal", runs)
    assert abs(_mean_speed(stuck, 3.0)) < 0.02
    assert (stuck.leg_state[stuck.n - 3000: stuck.n] == STATES.index("flight")).all()
    assert stuck.contact()[stuck.n - 1].all()
    assert _mean_speed(pronking, 3.0) > 0.6


def test_the_launch_start_leaves_at_the_gaits_upward_speed_and_settles_within_three_hops_without_a_stub():
    """From standing, Table 7's first stance leaves at about 0.3 m/s upward and its toes stub; the closed loop's
    launch (the legs swung from a +-38 deg crouch to their touchdown angles) leaves at over 0.5 m/s, and over
    four seeded starts reaches the steady gait (StartUp: SETTLE_HOPS clean hops) within 3 hops, stubbing nowhere
    before it, at the default 1 m/s and on the speed schedule's fast row (1.2 m/s)."""
    starts = [trial_start(TrialSettings(), i, 0, "sagittal") for i in range(4)]
    make = {"launch": lambda t: ClosedLoopPronk(FOUR_BAR, start_time=t),
            "launch at 1.2 m/s": lambda t: ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(speed=1.2), start_time=t),
            "table7": lambda t: ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(launch_angle=None), start_time=t)}
    logs = {name: run_batch(FOUR_BAR, "sagittal", [Run(m(t + 1.0), t + 3.5, initial, seed=i, gyro=GYRO)
                                                   for i, (t, initial) in enumerate(starts)])
            for name, m in make.items()}
    for name, runs in logs.items():
        for (t, _), log in zip(starts, runs):
            stances = Hops.of(log, t + 1.0).stance                 # the first begins at the first landing
            rise = log.body_pose()["vz_mps"][int(round((t + 1.0) / log.period)): stances[0][0]].max()
            stubs = toe_stubs(log)
            startup = StartUp.of(log, t + 1.0, cap=SETTLE_S, stubs=stubs)
            hops = sum(1 for a, _ in stances if a * log.period < startup.end)
            if name.startswith("launch"):
                assert rise > 0.5 and startup.settled and hops <= 3
                assert not [k for k in stubs if k * log.period < startup.end]
            else:
                assert rise < 0.4 and [k for k in stubs if k * log.period < startup.end]


def test_a_commanded_speed_is_held_within_five_percent_and_the_estimate_within_ten():
    """0.9 m/s commanded on Table 7's gait, the schedule off (inside the 0.85-0.95 m/s its theta_dot_1 law alone
    can hold) on linoleum: the mean speed over the last 6 s, and the controller's own estimate from its stance
    kinematics, against the true motion; the law regulates, its scale off its limits."""
    sim = Simulation(FOUR_BAR, "sagittal", seed=1, gyro=GYRO)
    controller = ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(speed=0.9, speed_schedule=False), start_time=1.0)
    log = sim.run(controller, 13.0)
    speed = _mean_speed(log, 6.0)
    assert speed == pytest.approx(0.9, rel=0.05)
    assert controller.speed_estimate == pytest.approx(speed, rel=0.10)
    scale = controller.rows["gait"][0, 0, 1] / controller.front.speed_1
    assert controller.scale_range == SCALE_RANGE and SCALE_RANGE[0] < scale < SCALE_RANGE[1]


def test_the_speed_schedule_holds_slow_and_fast_commands_within_five_percent():
    """0.4, 0.6 and 0.8 m/s commanded, below what Table 7's gait can be slowed to by theta_dot_1 alone, and 1.2 m/s,
    above what it can be raised to: each robot of one batch runs its command's scheduled gait (at 1.2 the fast
    row's, with its servo gains), and its mean speed over the last 6 s is within the issue's 5 % of the command,
    its estimate within 10 % of the truth, its theta_dot_1 scale off its limits."""
    speeds = (0.4, 0.6, 0.8, 1.2)
    controllers = [ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(speed=v), start_time=1.0) for v in speeds]
    logs = run_batch(FOUR_BAR, "sagittal", [Run(c, 13.0, seed=i, gyro=GYRO) for i, c in enumerate(controllers)])
    for v, c, log in zip(speeds, controllers, logs):
        assert c.front != TABLE7_FRONT and (c.front == FAST_FRONT) == (v > 1.0)
        speed = _mean_speed(log, 6.0)
        assert speed == pytest.approx(v, rel=0.05)
        assert c.speed_estimate == pytest.approx(speed, rel=0.10)
        scale = c.rows["gait"][0, 0, 1] / c.front.speed_1
        assert c.scale_range[0] < scale < c.scale_range[1]


def test_the_schedule_runs_its_rows_gaits_table7_at_1_m_s_and_a_given_gait_as_given():
    """At a row's speed the scheduled gait is that row's; between two rows each value is linear in the speed;
    at Table 7's row it is Table 7's, so the default 1 m/s command runs Table 7; a gait that is not Table 7's
    is run as given, and so is Table 7's with the schedule off."""
    for speed, offset, s1, s2, calibration, sweep, pitch_gain in SPEED_SCHEDULE:
        row = scheduled_gait(speed)
        front, back = row.front, row.back
        assert front.touchdown_angle == pytest.approx(TABLE7_FRONT.touchdown_angle + math.radians(offset), abs=1e-12)
        assert (front.speed_1, back.speed_1) == pytest.approx((TABLE7_FRONT.speed_1 * s1, TABLE7_BACK.speed_1 * s1))
        assert (front.speed_2, back.speed_2) == pytest.approx((TABLE7_FRONT.speed_2 * s2, TABLE7_BACK.speed_2 * s2))
        assert row.calibration == calibration and front.sweep_time == TABLE7_FRONT.sweep_time
        assert row.gains is None and row.back_trim == BACK_TRIM and row.scale_range == SCALE_RANGE
        assert row.back_sweep == sweep and row.pitch_rate_gain == pitch_gain
    (v0, *_), (v1, *_) = SPEED_SCHEDULE[0], SPEED_SCHEDULE[1]
    middle = scheduled_gait(0.5 * (v0 + v1)).front.speed_1
    assert middle == pytest.approx(0.5 * (scheduled_gait(v0).front.speed_1 + scheduled_gait(v1).front.speed_1))
    table7 = scheduled_gait(1.0)
    assert (table7.front, table7.back, table7.calibration) == (TABLE7_FRONT, TABLE7_BACK, SPEED_CALIBRATION)
    assert ClosedLoopPronk(FOUR_BAR).front == TABLE7_FRONT
    slow = ClosedLoopSettings(speed=0.5)
    given = TABLE7_FRONT.with_changes({"touchdown_angle": math.radians(20)})
    assert ClosedLoopPronk(FOUR_BAR, slow, front=given).front == given
    assert ClosedLoopPronk(FOUR_BAR, slow.with_changes({"speed_schedule": False})).front == TABLE7_FRONT


def test_above_table7_the_schedule_runs_the_fast_row_with_its_gains_trim_and_scale_range():
    """Above Table 7's row every command runs the fast row: the optimiser's efficient gait and servo gains (the
    values of examples/gaits/efficient.toml), the back group trimmed by its own trim unless one is given, the
    speed law's theta_dot_1 scale held to its own range (asked for its most, it gives the range's top); stance and
    flight gains other than the defaults are kept, and other servo settings do not stop the row's gains."""
    path = Path(__file__).resolve().parents[2] / "examples" / "gaits" / "efficient.toml"
    found = tomllib.loads(path.read_text())
    assert (FAST_FRONT, FAST_BACK) == tuple(GaitParams().with_changes(found["gait"][g]) for g in ("front", "back"))
    assert FAST_GAINS == ServoGains().with_changes(found["gains"])
    for speed in (1.0 + 1e-9, 1.2, 2.0):
        assert scheduled_gait(speed) == scheduled_gait(1.3)
    row = scheduled_gait(1.3)
    assert (row.front, row.back, row.gains, row.calibration) == (FAST_FRONT, FAST_BACK, FAST_GAINS, FAST_CALIBRATION)
    fast = ClosedLoopSettings(speed=1.2)
    c = ClosedLoopPronk(FOUR_BAR, fast)
    assert c.back.touchdown_angle == pytest.approx(FAST_BACK.touchdown_angle + FAST_BACK_TRIM)
    assert c.gains == FAST_GAINS.with_changes({"crouch_time": fast.launch_crouch_time})    # the launch's crouch
    assert c.scale_range == FAST_SCALE_RANGE and c.rows["loop_gains"][0, 7:9].tolist() == list(FAST_SCALE_RANGE)
    given = ClosedLoopPronk(FOUR_BAR, fast.with_changes({"back_touchdown_offset": 0.0}),
                            gains=ServoGains(stance_kp=5.0))
    assert given.back.touchdown_angle == FAST_BACK.touchdown_angle
    assert (given.gains.stance_kp, given.gains.flight_kp) == (5.0, ServoGains().flight_kp)
    landing = ClosedLoopPronk(FOUR_BAR, fast, gains=ServoGains(land_time=0.5)).gains
    assert landing.land_time == 0.5 and landing.flight_kp == FAST_GAINS.flight_kp
    for c, top in ((ClosedLoopPronk(FOUR_BAR, fast), FAST_SCALE_RANGE[1]), (ClosedLoopPronk(FOUR_BAR), SCALE_RANGE[1])):
        r = c.rows
        r["estimate"][0, 3] = 0.0                        # far below either command: the law asks for its most
        scale, _ = _stride_feedback(0, 10.0, 0.0, r["command"], r["loop_gains"], r["estimate"], r["loop_state"],
                                    np.full((1, 2), np.nan), MAX_STEER)
        assert scale == top
    assert ClosedLoopPronk(FOUR_BAR).back.touchdown_angle == pytest.approx(TABLE7_BACK.touchdown_angle + BACK_TRIM)


@pytest.mark.parametrize("speed", [0.5, 1.2])
def test_a_pronk_records_the_gait_its_closed_loop_ran(speed):
    """The run's summary names the gait the robot ran, SI: the schedule's, the back group trimmed, with the servo
    gains (at 1.2 m/s the fast row's; the launch's crouch time in them), the launch's flight as the detectors saw
    it (linoleum's 192-196 ms, module docstring), whether the floor was sensed slippery or grippy, and the sensors
    fitted."""
    run = pronk(FOUR_BAR, PronkSettings(controller="closed-loop", speed=speed, duration=4.0))
    row = scheduled_gait(speed)
    trimmed = row.back.touchdown_angle + row.back_trim
    gains = (row.gains or ServoGains()).with_changes({"crouch_time": ClosedLoopSettings().launch_crouch_time})
    gait_run = dict(run.summary["gait_run"])
    assert 0.190 <= gait_run.pop("launch_landing_s") <= 0.197
    assert gait_run == {"front": row.front.to_dict(),
                        "back": row.back.with_changes({"touchdown_angle": trimmed}).to_dict(),
                        "gains": gains.to_dict(), "slippery_floor": False, "grippy_floor": False}
    assert run.summary["sensors"] == {"gyro": "vg941-3d", "accelerometer": None}
    assert run.settings.to_dict()["closed_loop"]["speed"] == speed      # the run's record: the loop as it ran


def test_a_commanded_stop_brings_the_closed_loop_to_standing():
    """From 1 m/s, stopped at 8 s: every leg stands, hips within 1 deg of vertical, the body at rest at its
    standing height (measured 0.135 m, as the open loop's) within 0.4 m of where the stop came (measured 0.19 m),
    upright (measured 13.4 deg as it brakes). Its braking toes meet the speed trials' stub criterion once."""
    controller = ClosedLoopPronk(FOUR_BAR, start_time=1.2, stop_time=8.0)
    log = Simulation(FOUR_BAR, "sagittal", seed=0, gyro=GYRO).run(controller, 11.0)
    pose, k = log.body_pose(), int(round(8.0 / log.period))
    assert log.complete and np.all(log.leg_state[-1] == STATES.index("stand"))
    assert np.degrees(np.abs(log.qpos[-1, log.robot.hip_qpos])).max() < 1.0
    assert pose["z_m"][-1] == pytest.approx(0.135, abs=0.003)
    assert abs(pose["x_m"][-1] - pose["x_m"][-200]) < 1e-3                     # at rest over the last 0.2 s
    assert 0.0 < pose["x_m"][-1] - pose["x_m"][k] < 0.4
    assert np.degrees(np.abs(pose["pitch_rad"][k:])).max() < 20.0
    braking = [j * log.period for j in toe_stubs(log) if j >= k - 1000]        # the stub criterion, from 7 s
    assert len(braking) == 1 and 8.0 < braking[0] < 8.6                          # the stop's one (measured 8.33 s)


def test_a_commanded_yaw_rate_is_held_within_twenty_percent_and_the_heading_estimate_follows():
    """1.5 deg/s to the left on the 3D model (within what the steer can do: at its most the closed loop turns
    2.9-3.4 deg/s, module docstring): the mean yaw rate from 5 s on is within the issue's 20 % of it, and the
    heading integrated from the gyro's three calibrated rates (§3.5) follows the true heading within 3 %."""
    sim = Simulation(FOUR_BAR, "3d", seed=0, gyro=GYRO)
    controller = ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(yaw_rate=math.radians(1.5)), start_time=1.0)
    log = sim.run(controller, 31.0)
    yaw = np.unwrap(log.body_pose()["yaw_rad"])
    k1, k5, n = int(round(1.0 / log.period)), int(round(5.0 / log.period)), log.n
    rate = (yaw[n - 1] - yaw[k5]) / ((n - 1 - k5) * log.period)
    assert rate == pytest.approx(math.radians(1.5), rel=0.20)
    assert controller.heading_estimate == pytest.approx(yaw[n - 1] - yaw[k1], rel=0.03)


def test_the_back_pairs_sweeps_turn_the_steer_further_and_a_turn_is_measured_along_its_track():
    """At the steer's most (a 20 deg/s command on the 3D model), scaling the back pair's stance sweeps apart, left
    against right, turns the robot faster than the set-point offsets alone: the heading turns while the back pair
    stands alone (module docstring). And a turning run's distance is its ground track's (the speed along the
    body's heading, integrated), not its x."""
    def turning(sweep, speed=1.0):
        settings = ClosedLoopSettings(speed=speed, yaw_rate=math.radians(20.0), back_sweep_steer=sweep)
        return Run(ClosedLoopPronk(FOUR_BAR, settings, start_time=1.0), 16.0, seed=0, gyro=GYRO)
    # None: the schedule's (Table 7's BACK_SWEEP; at 0.5 m/s, next to the 0.49 m/s row's 0, about 0.004)
    offsets_only, both, slow_swept, slow = run_batch(FOUR_BAR, "3d", [turning(0.0), turning(None),
                                                                      turning(BACK_SWEEP, 0.5), turning(None, 0.5)])
    assert ClosedLoopPronk(FOUR_BAR).back_sweep == BACK_SWEEP
    k5 = int(round(5.0 / both.period))

    def rate(log):
        yaw = np.unwrap(log.body_pose()["yaw_rad"])
        return (yaw[log.n - 1] - yaw[k5]) / ((log.n - 1 - k5) * log.period)
    assert rate(both) > 1.2 * rate(offsets_only) > 0.0          # measured 3.2 against 2.4 deg/s
    assert rate(slow) > 1.05 * rate(slow_swept) > 0.0           # on the slow row's gait the sweep slows the turn
    pose = both.body_pose()
    along = pose["vx_mps"] * np.cos(pose["yaw_rad"]) + pose["vy_mps"] * np.sin(pose["yaw_rad"])
    track = both.travelled(k5, both.n)
    assert track == pytest.approx(float(np.sum(along[k5:both.n - 1])) * both.period, rel=0.01)
    assert both.forward_position[both.n - 1] - both.forward_position[k5] < 0.95 * track     # x reads the turn short
    with pytest.raises(ValueError, match="not a window"):
        both.travelled(k5, both.n + 1)


def test_the_heading_is_the_yaw_of_the_integrated_attitude():
    """Body rates that change in direction for 3 s at 1 kHz: the attitude is the product of each period's rotation
    taken in body axes (SciPy's, from the rotation vector, multiplied on the right) to 1e-12, and the heading its
    yaw, not the integral of the z rate (a world-axes product, on the left, misses the yaw by some 0.1 rad)."""
    from scipy.spatial.transform import Rotation

    period, q, truth, z_integral = 0.001, np.array([1.0, 0.0, 0.0, 0.0]), Rotation.identity(), 0.0
    for k in range(3000):
        rates = np.array([2.0 * math.sin(0.003 * k), 1.5 * math.cos(0.002 * k), 0.8])
        yaw = _turn_attitude(q, *rates, period)
        truth = truth * Rotation.from_rotvec(rates * period)
        z_integral += rates[2] * period
    xyzw = truth.as_quat()                                   # q and -q are one attitude
    assert min(np.abs(q[[1, 2, 3, 0]] - xyzw).max(), np.abs(q[[1, 2, 3, 0]] + xyzw).max()) < 1e-12
    assert yaw == pytest.approx(truth.as_euler("ZYX")[0], abs=1e-12)
    assert abs(yaw - z_integral) > 0.05


def test_the_gyro_rates_pass_the_robots_calibration():
    """The compiled step corrects each reading as §3.5's gyro interface does (decoupling, then each axis's error
    polynomial), with the robot's own unit's calibration, to 1e-12 rad/s, up to the gyro's +-500 deg/s."""
    calibration = robot_calibration()
    reported = np.random.default_rng(0).uniform(-8.7, 8.7, (200, 3))
    expected = GyroInterface.from_calibration(calibration).correct(reported)
    out = np.empty(3)
    for row, want in zip(reported, expected):
        _calibrated_rates(row, np.asarray(calibration.decoupling_matrix), calibration.error_polynomials, out)
        np.testing.assert_allclose(out, want, rtol=0.0, atol=1e-12)
    assert np.abs(expected - reported).max() > math.radians(20.0)      # the correction matters at such rates


class _Traced(ClosedLoopPronk):
    """The closed loop, keeping each period's duties, leg states and estimates (pitch, pitch rate, ...)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.trace = []

    def step(self, sensors):
        duty = super().step(sensors)
        self.trace.append(self.record(duty))
        return duty

    def record(self, duty):
        return np.ravel(duty).copy(), self.rows["leg_state"][0].copy(), self.rows["estimate"][0].copy()


def test_the_pitch_estimate_follows_the_body_over_twenty_seconds_of_pronking():
    """From a trial's start (the body up to 0.9 deg off level, the legs anywhere) through 20 s of pronking at
    0.8 m/s, the gyro's integrated pitch stays within 3 deg of the body's, compared 11 ms late (§3.6's apparent
    delay): the calibrated rates and the bias of the still half of the standing keep it from drifting (without
    either it drifted 8-15 deg by then)."""
    start, initial = trial_start(TrialSettings(), 1, 0, "sagittal")
    controller = _Traced(FOUR_BAR, ClosedLoopSettings(speed=0.8), start_time=start + 1.0)
    log = Simulation(FOUR_BAR, "sagittal", seed=1, gyro=GYRO).run(controller, start + 21.0, initial=initial)
    delay = int(round(0.011 / log.period))
    pitch = np.array([estimates[0] for _, _, estimates in controller.trace])
    estimate, truth = pitch[delay:], log.body_pose()["pitch_rad"][: len(pitch) - delay]
    assert not toe_stubs(log)
    assert np.degrees(np.abs(estimate - truth)).max() < 3.0


@pytest.mark.parametrize("fusion", [None, 2.0])
def test_the_accelerometers_gravity_pulls_a_wrong_pitch_estimate_back(fusion):
    """5 deg put into the pitch estimate at 5 s: the gyro alone keeps it (its stride mean within 1.5 deg of 5 at
    10 s), while fused with the accelerometer at tau = 2 s it decays as a critically damped loop, 5 (1 + t) e^-t
    deg with t in s (0.2 deg at 10 s), to within 1 deg. Unkicked, both stay within 2.5 deg of the body's (the
    fused one pulled off by the start's acceleration: 1.6-1.9 deg from 2 to 5 s, measured)."""
    accelerometer = accelerometer_preset("mems-10g") if fusion else None
    settings = ClosedLoopSettings(pitch_fusion_time=fusion)
    kick = Kick(5.0, (), (("pitch_estimate", math.radians(5.0)),))
    for kicked in (False, True):
        controller = _Traced(FOUR_BAR, settings, start_time=1.2)
        log, = run_batch(FOUR_BAR, "sagittal", [Run(controller, 10.0, seed=0, gyro=GYRO, accelerometer=accelerometer,
                                                    kick=kick if kicked else None)])
        pitch = np.array([estimates[0] for _, _, estimates in controller.trace])
        error = np.degrees(pitch - log.body_pose()["pitch_rad"][: len(pitch)])
        stride_mean = np.convolve(error, np.ones(250) / 250, mode="valid")     # over 0.25 s, a stride
        assert not toe_stubs(log)
        if not kicked:
            assert np.abs(stride_mean).max() < 2.5
        elif fusion:
            assert abs(stride_mean[-1]) < 1.0
        else:
            assert abs(stride_mean[-1] - 5.0) < 1.5


@pytest.mark.parametrize("leak", [None, 0.3])
def test_a_leaking_pitch_estimate_forgets_a_wrong_pitch_as_its_time_constant_says(leak):
    """5 deg put into the pitch estimate 50 ms into the launch's crouch, where nothing reads the estimate, so the
    kicked run's physics are the unkicked one's to the bit: the difference of their estimates is the leak's own
    decay, (1 - dt / tau)^n after n periods of dt, to 1e-9 (e^(-t / tau): 0.7 deg 0.6 s on at tau = 0.3 s). The
    gyro alone keeps it: 5 deg throughout."""
    settings = ClosedLoopSettings(pitch_leak_time=leak)
    kick = Kick(1.25, (), (("pitch_estimate", math.radians(5.0)),))
    controllers = [_Traced(FOUR_BAR, settings, start_time=1.2) for _ in range(2)]
    logs = [run_batch(FOUR_BAR, "sagittal", [Run(c, 1.9, seed=0, gyro=GYRO, kick=k)])[0]
            for c, k in zip(controllers, (None, kick))]
    assert np.array_equal(logs[0].body_pose()["pitch_rad"], logs[1].body_pose()["pitch_rad"])
    unkicked, kicked = (np.array([estimates[0] for _, _, estimates in c.trace]) for c in controllers)
    difference = kicked - unkicked
    n = np.arange(difference.size) - np.flatnonzero(difference)[0] + 1    # the kick comes before its period's step
    after = n >= 1
    decay = 1.0 if leak is None else (1.0 - logs[0].period / leak) ** n[after]
    np.testing.assert_allclose(difference[after], math.radians(5.0) * decay, rtol=1e-9)
    assert not difference[~after].any()


def test_the_pitch_fusion_needs_an_accelerometer_and_carries_its_average():
    fused = ClosedLoopSettings(pitch_fusion_time=2.0)
    plain, fusing = ClosedLoopPronk(FOUR_BAR), ClosedLoopPronk(FOUR_BAR, fused)
    assert (PronkController(FOUR_BAR).reads(), plain.reads(), fusing.reads()) == (
        {}, {"gyro": "vg941-3d"}, {"gyro": "vg941-3d", "accelerometer": "mems-10g"})
    assert {name: spec and spec.slug for name, spec in fitted_sensors(fusing).items()} == {
        "gyro": "vg941-3d", "accelerometer": "mems-10g"}
    with pytest.raises(InputError, match="reads the mems-10g accelerometer, which run 0 does not fit .none."):
        Simulation(FOUR_BAR, "sagittal", gyro=GYRO).run(fusing, 0.01)
    with pytest.raises(InputError, match="reads the vg941-3d gyro, which run 0 does not fit .none."):
        Simulation(FOUR_BAR, "sagittal").run(plain, 0.01)
    with pytest.raises(InputError, match="reads the vg941-3d gyro, which run 0 does not fit .enc-03j."):
        Simulation(FOUR_BAR, "sagittal", gyro=gyro_preset("enc-03j")).run(plain, 0.01)   # not its calibration's
    assert fusing.CARRIED == plain.CARRIED + ("level_force_x", "level_force_z")
    assert not fusing.stacks_with(plain)                     # their stride maps carry different states


def test_a_missed_command_fails_a_robustness_run():
    """Without its speed schedule the closed loop cannot hold 0.8 m/s (theta_dot_1 alone slows Table 7 to about
    0.85): the robustness case counts the run a failure of the command, not of the gait, and reports the speed it
    pronked at."""
    case = next(c for c in CASES if c.speed == 0.8)
    unscheduled = ClosedLoopSettings(speed=0.8, speed_schedule=False)
    outcomes = case_outcomes(FOUR_BAR, case, "closed-loop", 1, 12.5, 0,
                             make=lambda params, start: ClosedLoopPronk(params, unscheduled, start_time=start))
    row = case_row(case, "closed-loop", outcomes)
    assert row["successes"] == 0 and row["failures"] == ["missed the commanded speed by over 5%"]
    assert row["mean_hops_to_failure"] is None and row["achieved_speed_mps"] > 0.8 * 1.05
    assert row["command"]["speed_mps"] == 0.8


def test_a_batch_of_closed_loops_equals_its_runs_one_at_a_time():
    """Two commands, one on each side of Table 7's 1 m/s: a batch of two gaits and two servo gains."""
    commands = (ClosedLoopSettings(speed=0.9), ClosedLoopSettings(speed=1.1, speed_kp=0.3))
    make = [lambda s=s: ClosedLoopPronk(FOUR_BAR, s, start_time=0.5 + 0.1 * i) for i, s in enumerate(commands)]
    batch = run_batch(FOUR_BAR, "sagittal", [Run(m(), 4.0, seed=i, gyro=GYRO) for i, m in enumerate(make)], workers=2)
    for i, m in enumerate(make):
        single = Simulation(FOUR_BAR, "sagittal", seed=i, gyro=GYRO).run(m(), 4.0)
        assert np.array_equal(single.qpos[: single.n], batch[i].qpos[: batch[i].n])
        assert np.array_equal(single.duty[: single.n], batch[i].duty[: batch[i].n])


def test_the_closed_loop_needs_a_standing_start(capsys, tmp_path):
    with pytest.raises(InputError, match="at least 0.1 s"):
        ClosedLoopPronk(FOUR_BAR, start_time=0.05)
    out = tmp_path / "early"
    assert main(["pronk", "--controller", "closed-loop", "--start", "0.05", "--out", str(out)]) == 2
    assert "--start = 0.05 s is too early" in capsys.readouterr().err and not out.exists()


def test_closed_loop_commands_are_refused_where_they_do_not_apply(capsys):
    with pytest.raises(InputError, match="closed-loop"):
        PronkSettings(speed=0.8).validate()
    with pytest.raises(InputError, match="sagittal model cannot turn"):
        PronkSettings(controller="closed-loop", yaw_rate=0.2).validate()
    with pytest.raises(InputError, match="of the same sign"):
        PronkSettings(controller="closed-loop", model="3d", yaw_rate=0.2, turn_angle=-1.0).validate()
    with pytest.raises(InputError, match="closed_loop.turn_angle = 1 rad needs a closed_loop.yaw_rate"):
        PronkSettings(controller="closed-loop", model="3d", yaw_rate=-0.2,            # a file's turn, the other way
                      closed_loop=ClosedLoopSettings(yaw_rate=0.3, turn_angle=1.0)).validate()
    assert main(["pronk", "--speed", "0.8"]) == 2
    assert "controller" in capsys.readouterr().err
    assert main(["pronk", "--controller", "closed-loop", "--speed", "3"]) == 2
    assert "speed" in capsys.readouterr().err
    with pytest.raises(InputError, match="slippery floor's -9 deg: slip_trim"):      # a back landing past vertical
        ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(back_touchdown_offset=math.radians(-9),
                                                     slip_trim=math.radians(-9)))


class _Pushed(HoldPosture):
    """The stand's servo, with ``extra`` duty on every hip from ``t0`` for 10 ms."""

    def __init__(self, extra, t0=1.0):
        super().__init__()
        self.extra, self.t0 = extra, t0

    def step(self, sensors):
        duty = super().step(sensors)
        return np.clip(duty + (self.extra if self.t0 <= sensors.time < self.t0 + 0.01 else 0.0), -1.0, 1.0)


def test_a_stance_hips_push_turns_the_body_nose_up_as_its_reaction_says():
    """The pitch-rate gain's premise (module docstring): more duty on the hips of legs on the ground turns the
    body against them, nose up (- pitch), at most by the hips' reaction torque over the body's pitch inertia
    (Table 9's 0.171 kg m^2; the legs and the toes' ground forces take the rest: measured 72 %); less, nose down."""
    base = Simulation(FOUR_BAR, "sagittal").run(_Pushed(0.0), 1.05)
    k0, k1 = 1000, 1010
    for extra in (0.1, -0.1):
        log = Simulation(FOUR_BAR, "sagittal").run(_Pushed(extra), 1.05)
        rate = log.body_pose()["pitch_rate_radps"] - base.body_pose()["pitch_rate_radps"]
        acceleration = (rate[k1] - rate[k0]) / ((k1 - k0) * log.period)
        reaction = -(log.hip_torque[k0:k1] - base.hip_torque[k0:k1]).sum(axis=1).mean() / FOUR_BAR.body.pitch_inertia
        assert np.sign(acceleration) == np.sign(reaction) == -np.sign(extra)
        assert 0.5 < acceleration / reaction < 1.0


def test_the_pitch_rate_gain_adds_its_duty_to_the_stance_legs_only():
    """Up to the first stance the runs with and without the gain are the same; in its first period every stance
    leg's duty is the gain times the pitch-rate estimate higher, the others' as they were."""
    traces = []
    for gain in (0.0, 0.025):
        loop = _Traced(FOUR_BAR, ClosedLoopSettings(pitch_rate_gain=gain), start_time=1.0)
        Simulation(FOUR_BAR, "sagittal", gyro=GYRO).run(loop, 2.5)
        traces.append(loop.trace)
    stance = [STATES.index("stance_1"), STATES.index("stance_2")]
    k = next(k for k, (_, states, _) in enumerate(traces[0]) if np.isin(states, stance).any())
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(traces[0][:k], traces[1][:k]))
    (without, states, estimates), (with_gain, _, _) = traces[0][k], traces[1][k]
    rate = estimates[1]
    on = np.isin(states, stance)
    assert rate != 0.0 and np.allclose(with_gain[on] - without[on], 0.025 * rate, atol=1e-15)
    assert np.array_equal(with_gain[~on], without[~on])
    assert ClosedLoopPronk(FOUR_BAR).pitch_rate_gain == PITCH_RATE_GAIN
    assert ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(speed=1.2)).pitch_rate_gain == 0.0      # the fast row


def test_a_launch_landing_the_detectors_miss_marks_the_floor_slippery_and_lands_the_back_legs_steeper():
    """On tile the detectors miss the launch's landing and its flight times out (0.3 s): at the sixth front landing,
    not before, the back group's touchdown angle gains ``slip_trim`` and the stance legs take 0.03 of the pitch
    rate. On linoleum the launch's landing is seen and the run is the one without the law, to the bit (its body's
    pitch over 4 s, seed 0)."""
    trim = math.radians(-4.0)
    for surface in ("tile", "linoleum"):
        params = FOUR_BAR.with_overrides({"ground.surface": surface})
        runs = {t: _SlipTraced(params, ClosedLoopSettings(slip_trim=t), start_time=1.2) for t in (trim, None)}
        logs = {t: run_batch(params, "sagittal", [Run(c, 4.0, seed=0, gyro=GYRO)])[0] for t, c in runs.items()}
        sensed = runs[trim]
        landings, back, gain = (np.array(column) for column in zip(*sensed.trace))
        slippery = surface == "tile"
        assert landings[-1] >= SLIP_AFTER and sensed.slippery_floor is slippery
        assert runs[None].slippery_floor is False                                   # no sensing without the law
        assert back[0] == pytest.approx(TABLE7_BACK.touchdown_angle + BACK_TRIM, abs=1e-12)
        changed = np.flatnonzero(back != back[0])
        if slippery:
            assert landings[changed[0]] == SLIP_AFTER and landings[changed[0] - 1] == SLIP_AFTER - 1
            assert np.all(back[changed[0]:] == back[0] + trim) and np.all(gain[changed[0]:] == SLIP_PITCH_RATE_GAIN)
            assert np.all(gain[:changed[0]] == PITCH_RATE_GAIN)
        else:
            assert changed.size == 0
            assert np.array_equal(logs[None].body_pose()["pitch_rad"], logs[trim].body_pose()["pitch_rad"])


@pytest.mark.parametrize("surface, speed", [("carpet", 1.0), ("carpet", 1.2), ("linoleum", 1.0)])
def test_a_launch_landing_early_marks_the_floor_grippy_and_takes_the_grippy_speeds_gait_there(surface, speed):
    """On carpet the launch lands sooner than ``GRIPPY_LANDING`` (173-181 ms, module docstring): at that landing, not
    before, the robot's rows take the speed schedule's gait, servo gains, calibration, scale range and command for
    ``grippy_speed`` (from the fast row at 1.2 m/s: its own gains and range until then), and it pronks at that speed
    (the last 3 s of 8). On linoleum (192-196 ms) the run is the one without the law, to the bit."""
    params = FOUR_BAR.with_overrides({"ground.surface": surface})
    runs = {v: _GrippyTraced(params, ClosedLoopSettings(speed=speed, grippy_speed=v), start_time=1.2)
            for v in (0.5, None)}
    logs = {v: run_batch(params, "sagittal", [Run(c, 8.0, seed=0, gyro=GYRO)])[0] for v, c in runs.items()}
    sensed, slow = runs[0.5], ClosedLoopPronk(params, ClosedLoopSettings(speed=0.5), start_time=1.2)
    start = ClosedLoopPronk(params, ClosedLoopSettings(speed=speed), start_time=1.2).rows
    landings, command = (np.array(column) for column in zip(*sensed.trace))
    if surface == "carpet":
        assert sensed.grippy_floor and sensed.launch_landing < GRIPPY_LANDING
        assert np.all(command[landings == 0] == speed) and np.all(command[landings >= 1] == 0.5)
        r, s = sensed.rows, slow.rows
        assert np.array_equal(r["gains"], s["gains"]) and np.array_equal(r["base_speed"], s["base_speed"])
        held = [0, 2, 3, 4]                                     # every gait value but theta_dot_1, the speed law's
        assert np.array_equal(r["gait"][0][:, held], s["gait"][0][:, held])
        assert np.array_equal(r["loop_gains"][0, 6:11], s["loop_gains"][0, 6:11])
        assert np.array_equal(start["gains"], s["gains"]) is (speed == 1.0)       # the fast row's own gains
        x = logs[0.5].body_pose()["x_m"]
        assert (x[-1] - x[-3001]) / 3.0 == pytest.approx(0.5, rel=0.1)
    else:
        assert not sensed.grippy_floor and sensed.launch_landing > GRIPPY_LANDING and np.all(command == 1.0)
        assert np.array_equal(logs[None].qpos, logs[0.5].qpos)


def test_the_grippy_floors_law_keeps_to_the_launch_its_landing_times_were_measured_with():
    """A launch from 30 deg lands early on linoleum too (176 ms against 192-196): there the law is off. Table 7's
    start has no launch to time."""
    launch = ClosedLoopSettings(launch_angle=math.radians(30.0))
    controller = ClosedLoopPronk(FOUR_BAR, launch, start_time=1.2)
    run_batch(FOUR_BAR, "sagittal", [Run(controller, 3.0, seed=0, gyro=GYRO)])
    assert controller.launch_landing < GRIPPY_LANDING and not controller.grippy_floor
    table7_start = ClosedLoopPronk(FOUR_BAR, ClosedLoopSettings(launch_angle=None), start_time=1.2)
    run_batch(FOUR_BAR, "sagittal", [Run(table7_start, 3.0, seed=0, gyro=GYRO)])
    assert table7_start.rows["slip"][0, 1] > 0 and math.isnan(table7_start.launch_landing)    # landed, no launch


class _GrippyTraced(_Traced):
    """The closed loop, keeping each period's front landing count and commanded speed."""

    def record(self, duty):
        return self.rows["slip"][0, 1], self.rows["command"][0, 0]


class _SlipTraced(_Traced):
    """The closed loop, keeping each period's front landing count, back touchdown angle and pitch-rate gain."""

    def record(self, duty):
        return self.rows["slip"][0, 1], self.rows["gait"][0, 1, 0], self.rows["loop_gains"][0, 10]
