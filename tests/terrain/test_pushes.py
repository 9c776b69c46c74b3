"""Pushes on the body (rhex.simulation.pushes): an impulse changes the robot's momentum by itself, in flight,
where nothing else pushes it sideways; bad pushes are refused with the form allowed."""

import mujoco
import numpy as np
import pytest

from rhex.cli.main import main
from rhex.control import HoldPosture
from rhex.errors import InputError
from rhex.experiments.pronk import PronkSettings, pronk
from rhex.params import RobotParams
from rhex.simulation import InitialState, Run, Simulation, run_batch
from rhex.simulation.pushes import CYCLE, parse_push

P = RobotParams()


def momentum(log, k: int) -> np.ndarray:
    """The whole robot's linear momentum (N*s, world x, y, z) at log row k."""
    m, d = log.robot.model, mujoco.MjData(log.robot.model)
    log.load_row(k, d)
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    root = log.robot.body_id
    return d.subtree_linvel[root] * m.body_subtreemass[root]       # a new array: d goes with the call


@pytest.mark.parametrize("kind", ["sagittal", "3d"])
def test_an_impulse_in_flight_changes_the_momentum_by_itself(kind):
    """Released 0.5 m up: in flight until ~0.3 s. Pushed 2 N*s forward and 1.5 N*s up at 0.1 s: over 0.05-0.15 s
    the momentum gains (2, 0, 1.5) N*s besides gravity's -M g dt."""
    pushes = (parse_push("2@0.1"), parse_push("1.5@0.1:z"))
    log = Simulation(P, kind).run(HoldPosture(), 0.2, initial=InitialState(height=0.9), pushes=pushes)
    k1, k2 = 50, 150
    total = log.robot.model.body_subtreemass[log.robot.body_id]
    gained = momentum(log, k2) - momentum(log, k1)
    gravity = -total * P.sim.gravity * (k2 - k1) * log.period
    assert log.toe_clearance()[:k2].min() > 0.0                         # in flight throughout
    np.testing.assert_allclose(gained, [2.0, 0.0, 1.5 + gravity], atol=1e-6)


def test_a_random_push_falls_within_a_hop_cycle_from_the_middle_and_is_seeded():
    push = parse_push("2@random:-x")
    times = [push.at(10.0, seed) for seed in range(50)]
    assert all(5.0 <= t < 5.0 + CYCLE for t in times) and len(set(times)) == 50
    assert push.at(10.0, 3) == push.at(10.0, 3) and push.at(10.0, 3, 1) != push.at(10.0, 3, 0)   # a run's second
    assert push.direction == (-1.0, 0.0, 0.0)


def test_a_push_acts_over_the_control_period_that_holds_its_time():
    """At 0.3 s: period 300 (0.3 / 0.001 is 299.99999999999994 in floating point); row k is the state at k ms."""
    log = Simulation(P, "sagittal").run(HoldPosture(), 0.4, initial=InitialState(height=0.9),
                                        pushes=(parse_push("2@0.3"),))
    vx = log.qvel[:, 0]
    assert abs(vx[300]) < 1e-6 < vx[301]


def test_a_pushed_robot_in_a_batch_is_its_single_run():
    pushes = (parse_push("3@0.3"),)
    alone = Simulation(P, "sagittal", seed=1).run(HoldPosture(), 0.6, pushes=pushes)
    batch = run_batch(P, "sagittal", [Run(HoldPosture(), 0.6, seed=1, pushes=pushes), Run(HoldPosture(), 0.6)])
    assert np.array_equal(batch[0].qpos[:alone.n], alone.qpos[:alone.n]) and alone.complete
    assert abs(batch[0].forward_position[-1]) > 1e-3 > abs(batch[1].forward_position[-1])   # only it moved


@pytest.mark.parametrize("text, words", [("2", "not a push"), ("x@1", "not a push"), ("2@1:w", "not a push"),
                                         ("0@1", "impulse is out of range"), ("30@1", "at most 20"),
                                         ("2@-1", "time is out of range")])
def test_bad_pushes_are_refused_with_the_form_allowed(text, words):
    with pytest.raises(InputError) as error:
        parse_push(text)
    assert words in str(error.value)


def test_a_sideways_push_needs_the_3d_model():
    with pytest.raises(InputError, match="needs the 3D model"):
        Simulation(P, "sagittal").run(HoldPosture(), 0.1, pushes=(parse_push("1@0.05:y"),))


@pytest.mark.parametrize("argv, words", [(["--push", "2@50"], "before the run's end, 5 s"),
                                         (["--push", "1@1:y"], "needs the 3D model")])
def test_a_push_the_run_cannot_take_is_refused_before_anything_is_written(tmp_path, capsys, argv, words):
    out = tmp_path / "run"
    assert main(["simulate", *argv, "--out", str(out)]) == 2
    assert words in capsys.readouterr().err and not out.exists()


def test_a_pronks_record_gives_the_time_its_random_push_was_drawn():
    """`rhex pronk`'s summary names each push's time: the run pushed at it is, to the bit, the run pushed at
    random."""
    drawn = pronk(P, PronkSettings(duration=4.0, push=("2@random:-x",)), seed=3)
    (push,) = drawn.summary["pushes"]
    assert push["impulse_ns"] == 2.0 and push["direction"] == [-1.0, 0.0, 0.0] and 2.0 <= push["time_s"] < 2.0 + CYCLE
    fixed = pronk(P, PronkSettings(duration=4.0, push=(f"2@{push['time_s']!r}:-x",)), seed=3)
    assert np.array_equal(drawn.log.qvel, fixed.log.qvel)
    assert not np.array_equal(drawn.log.qvel, pronk(P, PronkSettings(duration=4.0), seed=3).log.qvel)
