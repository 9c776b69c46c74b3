"""The stride map's parts: kicks change exactly what they name, and the map fitted about the open-loop gait
predicts a kick it was not fitted on (rhex.simulation.kicks, rhex.experiments.stability)."""

import math

import mujoco
import numpy as np
import pytest

from rhex.control.closed_loop import ClosedLoopPronk, ClosedLoopSettings, scheduled_gait
from rhex.control.pronk import PronkController
from rhex.errors import ExperimentFailed, InputError
from rhex.experiments import stability as st
from rhex.model import build_model
from rhex.params import RobotParams
from rhex.simulation import InitialState, Run, run_batch
from rhex.simulation.kicks import THREE_D, Kick, body_coordinates, kick_body

P = RobotParams()


def _run(kick=None, duration=2.5):
    return Run(PronkController(P, start_time=0.2), duration, InitialState(), seed=3, kick=kick)


def test_a_zero_kick_leaves_the_run_to_the_bit_and_a_kick_changes_what_it_names_by_its_amount():
    plain, zero, kicked = run_batch(P, "sagittal", [_run(), _run(Kick(2.0)), _run(Kick(2.0, (
        ("height", 0.01), ("forward_speed", 0.5), ("pitch", 0.02), ("pitch_rate", -0.3))))])
    assert np.array_equal(plain.qpos, zero.qpos) and np.array_equal(plain.qvel, zero.qvel)
    k = 2000
    assert np.array_equal(kicked.qpos[:k], plain.qpos[:k])
    change = body_coordinates(kicked.robot, kicked.qpos[k:k + 1], kicked.qvel[k:k + 1]) - \
        body_coordinates(plain.robot, plain.qpos[k:k + 1], plain.qvel[k:k + 1])
    assert change[0] == pytest.approx([0.01, 0.5, 0.02, -0.3], abs=1e-12)
    # 0.5 m/s forward is about 2.4 J more kinetic energy than the 1 J slack: the energy check counts the kick
    assert kicked.complete, kicked.failure


def test_a_kick_of_the_3d_body_changes_its_coordinates_by_the_amounts_and_nothing_else():
    robot = build_model(P, "3d")
    qpos, qvel = np.zeros(robot.model.nq), np.zeros(robot.model.nv)
    qpos[3:7] = [math.cos(0.4), 0.05, 0.03, math.sin(0.4)]          # yawed about 46 deg, a little rolled and pitched
    qpos[3:7] /= np.linalg.norm(qpos[3:7])
    qpos[2], qvel[:6] = 0.2, [0.7, -0.2, 0.1, 0.3, -0.4, 0.5]
    before = body_coordinates(robot, qpos[None], qvel[None])[0]
    changes = dict(zip(THREE_D, (0.01, 0.2, -0.1, 0.03, -0.02, 0.5, 0.6, -0.7)))
    kicked_q, kicked_v = qpos.copy(), qvel.copy()
    kick_body(robot, kicked_q, kicked_v, tuple(changes.items()))
    after = body_coordinates(robot, kicked_q[None], kicked_v[None])[0]
    assert after - before == pytest.approx(list(changes.values()), abs=1e-9)
    # the conventions, against MuJoCo's: a pitch kick tips the body's x axis down (+ nose down) by its amount
    only_pitch = qpos.copy()
    kick_body(robot, only_pitch, qvel.copy(), (("pitch", 0.1),))
    nose, tipped = np.zeros(3), np.zeros(3)
    mujoco.mju_rotVecQuat(nose, np.array([1.0, 0.0, 0.0]), qpos[3:7])
    mujoco.mju_rotVecQuat(tipped, np.array([1.0, 0.0, 0.0]), only_pitch[3:7])
    assert math.asin(-tipped[2]) - math.asin(-nose[2]) == pytest.approx(0.1, abs=1e-9)
    # a kick that names no attitude leaves the quaternion to the bit
    unturned = qpos.copy()
    kick_body(robot, unturned, qvel.copy(), (("height", 0.01), ("yaw_rate", 0.2)))
    assert np.array_equal(unturned[3:7], qpos[3:7]) and unturned[2] == qpos[2] + 0.01


def test_kicks_name_what_the_model_and_controller_carry_and_the_closed_loop_carries_its_estimates():
    with pytest.raises(InputError, match="allowed: height, forward_speed, pitch, pitch_rate"):
        run_batch(P, "sagittal", [_run(Kick(1.0, (("roll", 0.1),)))])
    with pytest.raises(InputError, match="carries no such state; allowed: none"):
        run_batch(P, "sagittal", [_run(Kick(1.0, (), (("speed_integral", 0.1),)))])
    loop = ClosedLoopPronk(P, start_time=0.2)
    changes = {"speed_integral": 0.02, "pitch_estimate": 0.01, "front_speed_1": 0.3, "back_speed_1": -0.5,
               "pending_scale": 0.04}
    before = dict(zip(loop.CARRIED, loop.carried()))
    loop.kick(0, tuple(changes.items()))
    after = dict(zip(loop.CARRIED, loop.carried()))
    assert {name: after[name] - before[name] for name in changes} == pytest.approx(changes)
    assert np.isnan(before["speed_estimate"]) and np.isnan(after["speed_estimate"])   # none before a stride


def test_the_stride_map_at_the_reference_is_the_unkicked_runs_next_apex_in_the_same_phase():
    """The map's section, stop, interpolation and offset tau, against the apexes found in a free run's log."""
    gait = st.Gait(P, "sagittal", False, 1.0, 0, 1)
    section = st.find_section(gait, 5.0)
    (value,), (stride,), why = st.stride_maps(gait, section, np.zeros((1, section.x0.size)))
    (free,) = run_batch(P, "sagittal", [gait.run(P, section.kick_time + 1.5)])
    assert 0.0 <= section.tau < free.period and why == [""]
    later = [t for t, _ in st.row_apexes(free, int(round(section.kick_time / free.period)), section.phase)
             if t >= section.kick_time + st.EARLIEST * section.stride]
    assert stride == pytest.approx(later[0] + section.tau - section.kick_time, abs=1e-9)
    # the map's value extrapolates a little past the last period it saw, the log's interpolates: within 1 % of a
    # step (a period's error in tau would be some 15 %: the pitch turns 0.1 deg a period)
    assert np.abs(value - st.coordinates_at(free, np.array([later[0] + section.tau]))[0]) / section.steps == \
        pytest.approx(np.zeros(4), abs=0.01)
    # the stride is the gait's: its two flights, the second barely rising, make one stride of about 0.56 s
    assert stride == pytest.approx(section.stride, abs=0.01)


def test_the_multipliers_are_the_eigenvalues_in_units_of_the_steps_named_by_their_largest_component():
    section = st.Section(("height", "pitch"), 2, np.array([0.002, 0.01]), 1.0, 0.0, np.zeros(2), np.zeros(6), 0.5)
    scaled = np.array([[0.5, 0.0], [0.3, -0.9]])            # in steps: eigenvalues 0.5 (mostly height), -0.9 (pitch)
    jac = scaled * section.steps[:, None] / section.steps[None, :]
    found = st.multipliers(jac, section)
    assert [(m["re"], m["im"], m["direction"]) for m in found] == [
        (pytest.approx(-0.9), 0.0, "pitch"), (pytest.approx(0.5), 0.0, "height")]
    assert found[0]["abs"] == pytest.approx(0.9)


def test_bad_settings_are_refused_naming_what_is_allowed_and_nothing_is_written(tmp_path, capsys):
    from rhex.cli.main import main

    out = tmp_path / "out"
    assert main(["stability", "--grid", "4", "--out", str(out)]) == 2
    assert "allowed: an odd number" in capsys.readouterr().err
    assert main(["stability", "--speed", "0.8", "--out", str(out)]) == 2
    assert "closed-loop only" in capsys.readouterr().err
    assert main(["stability", "--set", "ground.terrain=slope:5", "--out", str(out)]) == 2
    assert "allowed: flat" in capsys.readouterr().err
    assert not out.exists()


def test_where_the_map_has_no_jacobian_the_analysis_says_so_and_still_measures_the_rest(monkeypatch):
    """A gait whose kicked strides end at another apex (the closed loop's at 1 m/s) has no multipliers: the
    analysis reports why, with no fixed point, and measures the basin, the hops to failure and the step about
    the reference apex."""
    why = "the stride map is not defined about the point: kicks of height end the stride elsewhere (at another apex)"

    def undefined(*args, **kwargs):
        raise ExperimentFailed(why)

    monkeypatch.setattr(st, "jacobians", undefined)
    result = st.stability(P, st.StabilitySettings(warm_up=3.0, newton=0, grid=3, basin_time=1.0, rough_runs=1,
                                                  rough_duration=5.0))
    out = result.to_json()
    assert out["multipliers"] == [] and out["max_abs"] is None and out["map_undefined"] == why
    assert not out["found"] and not out["converged"]
    assert 0.0 <= out["basin"]["fraction"] <= 1.0 and len(out["basin"]["slices"]) == 2
    assert [r["rough_cm"] for r in out["hops_to_failure"]] == [0.5, 1.0, 2.0]
    assert "no multipliers: " + why in result.report()


def test_the_closed_loops_gains_reach_the_gait_analysed():
    """``closed_loop`` (a settings file's) is the analysed controller's, with the analysis's speed on top."""
    gait = st.Gait(P, "sagittal", True, 0.5, 0, 1, ClosedLoopSettings(speed_ki=0.1, back_touchdown_offset=0.0))
    loop = gait.controller(P, 1.2)
    assert loop.settings.speed_ki == 0.1 and loop.settings.speed == 0.5
    assert loop.back.touchdown_angle == scheduled_gait(0.5).back.touchdown_angle       # no trim
