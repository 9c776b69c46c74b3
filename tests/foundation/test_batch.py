"""The batch runner: robots in lockstep give, to the bit, the logs of the same runs one at a time.

Each robot has its own seed (sensor noise), initial state, duration, stop condition and controller
settings; robots that end early drop out. Vectorised controllers (the pronk, the stand) are stacked
into one over the robot axis; the others run side by side. MuJoCo's batch is bit-identical to one
``MjData`` per robot at any thread count, so the logs must be too.
"""

import dataclasses
import math

import numpy as np
import pytest

from rhex.control import HoldPosture, RestThenMove
from rhex.control.interface import PerRobot
from rhex.control.pitch_pronk import PitchControlledPronk
from rhex.control.pronk import TABLE7_FRONT, PronkController
from rhex.control.tripod import TripodGait, TripodWalk
from rhex.params import LEG_SETS, RobotParams
from rhex.sensing.gyro import gyro_preset
from rhex.simulation import InitialState, Run, Simulation, run_batch, run_groups

P = RobotParams().with_overrides(LEG_SETS["four-bar"])
FIELDS = ("qpos", "qvel", "motor", "scalars", "energy", "leg_state", "imu")


def pronk(i: int) -> PronkController:
    front = dataclasses.replace(TABLE7_FRONT, touchdown_angle=math.radians(18 + i))      # a gait per robot
    return PronkController(P, front, start_time=0.2 + 0.02 * i)


def runs(make, n: int, gyro=None) -> list[Run]:
    """``n`` runs that differ in seed, start, duration, and one stopped early by its condition."""
    return [Run(make(i), 0.8 + 0.1 * i, InitialState(pitch=0.01 * i), seed=7 + i, gyro=gyro,
                stop=(lambda body, t: t >= 0.5) if i == 1 else None) for i in range(n)]


def assert_same_logs(batch, singles):
    assert [log.n for log in batch] == [log.n for log in singles]
    for a, b in zip(batch, singles):
        assert a.complete == b.complete
        for name in FIELDS:
            assert np.array_equal(getattr(a, name)[:a.n], getattr(b, name)[:b.n]), name


def walk(i: int) -> TripodWalk:
    return TripodWalk(P, TripodGait(period=0.53 + 0.05 * i), start_time=0.1, stop_time=0.5)   # a gait per robot


@pytest.mark.parametrize("kind, make", [("sagittal", pronk), ("3d", pronk), ("sagittal", lambda i: HoldPosture(0.02 * i)),
                                        ("3d", lambda i: HoldPosture(0.02 * i)), ("3d", walk)],
                         ids=["pronk-sagittal", "pronk-3d", "stand-sagittal", "stand-3d", "tripod-3d"])
def test_a_batch_is_its_runs_one_at_a_time_to_the_bit(kind, make):
    singles = runs(make, 3)
    one_at_a_time = [Simulation(P, kind, seed=r.seed).run(r.controller, r.duration, initial=r.initial, stop=r.stop)
                     for r in singles]
    assert one_at_a_time[1].n == 500 and one_at_a_time[2].n == 1000          # stopped early; its own duration
    for workers in (1, 2):
        batch = runs(make, 3)
        assert_same_logs(run_batch(P, kind, batch, workers=workers), one_at_a_time)
        # each original controller ends as its single run's did (a stacked one's rows are views of the batch's)
        for a, b in zip(batch, singles):
            assert np.array_equal(a.controller.target, b.controller.target)


def test_vectorised_controllers_are_stacked_over_the_robot_axis():
    batch = runs(pronk, 3)
    stacked = PronkController.stack([r.controller for r in batch])
    assert stacked.robots == 3 and stacked.target.shape == (3, 6) and batch[0].controller.target.shape == (6,)
    singles = runs(pronk, 3)
    for r in singles:
        Simulation(P, "sagittal", seed=r.seed).run(r.controller, r.duration, initial=r.initial, stop=r.stop)
    run_batch(P, "sagittal", batch)
    for a, b in zip(batch, singles):
        assert np.array_equal(a.controller.first_touchdown, b.controller.first_touchdown, equal_nan=True)
        assert np.array_equal(a.controller.leg_state, b.controller.leg_state)


@pytest.mark.parametrize("kind, make, gyro", [
    ("3d", lambda i: RestThenMove(TripodWalk(P), 0.2 + 0.1 * i), None),
    ("sagittal", lambda i: PitchControlledPronk(P, "kinematic", start_time=1.0 + 0.01 * i), gyro_preset("vg941-3d")),
], ids=["rest-then-walk", "pitch-pronk"])
def test_controllers_that_are_not_vectorised_run_side_by_side_to_the_bit(kind, make, gyro):
    assert isinstance(make(0).stack([make(0), make(1)]), PerRobot)
    batch = runs(make, 2, gyro)
    one_at_a_time = [Simulation(P, kind, seed=r.seed, gyro=gyro).run(r.controller, r.duration, initial=r.initial,
                                                                      stop=r.stop) for r in runs(make, 2, gyro)]
    assert_same_logs(run_batch(P, kind, batch, workers=2), one_at_a_time)
    if gyro is not None:                         # the ended robot's controller was not driven after its end
        assert [len(r.controller.history) for r in batch] == [log.n for log in one_at_a_time]


def test_batches_of_different_models_side_by_side_on_threads_are_the_batches_one_at_a_time():
    groups = [(P, "sagittal", runs(pronk, 2)), (P, "3d", runs(pronk, 2))]
    alone = [run_batch(params, kind, batch) for params, kind, batch in
             [(P, "sagittal", runs(pronk, 2)), (P, "3d", runs(pronk, 2))]]
    for threaded, sequential in zip(run_groups(groups, workers=2), alone):
        assert_same_logs(threaded, sequential)


def test_a_batch_reports_the_fraction_of_its_robots_steps_done():
    done = []
    run_batch(P, "sagittal", runs(lambda i: HoldPosture(), 3), progress=done.append)
    # 0.8, 0.9 and 1.0 s runs, the second stopped at 0.5 s: it counts whole from then on
    assert done == sorted(done) and 0.0 <= done[0] < 0.05 and 0.95 < done[-1] <= 1.0
    assert np.diff(done).max() > 0.14      # when the stopped one ended, its last 400 of 2700 steps at once


def test_a_robot_that_diverges_drops_out_with_the_cause_its_single_run_gives():
    """A NaN velocity (poked in through a stop condition at 50 ms): MuJoCo warns and resets that robot's data, and
    the energy check stops it; the batch's other robot runs on to its end."""
    def poison(body, t):
        if abs(t - 0.05) < 1e-9:
            body._qvel[2] = np.nan
        return False

    alone = Simulation(P, "sagittal").run(HoldPosture(), 0.2, stop=poison)
    logs = run_batch(P, "sagittal", [Run(HoldPosture(), 0.2, stop=poison), Run(HoldPosture(), 0.2)], workers=2)
    assert not alone.complete and "QVEL at DOF 2" in alone.failure.cause
    assert str(logs[0].failure) == str(alone.failure) and logs[0].n == alone.n < 100
    assert logs[1].complete and logs[1].n == 200
