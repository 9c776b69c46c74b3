"""Both MuJoCo models compile, run cleanly and stand the way the spring-mass statics say."""

import math

import mujoco
import numpy as np
import pytest

from rhex.control import HoldPosture
from rhex.experiments.drop_test import run_drop
from rhex.model import build_model
from rhex.model.surfaces import SURFACES
from rhex.params import LEG_SETS, RobotParams
from rhex.simulation import InitialState, Simulation

P = RobotParams()


@pytest.mark.parametrize("kind", ["sagittal", "3d"])
@pytest.mark.parametrize("surface", sorted(SURFACES))
def test_compiles_and_runs_random_duty_without_warnings(kind, surface, random_duty):
    sim = Simulation(P.with_overrides({"ground.surface": surface}), kind)
    log = sim.run(random_duty(seed=1), 1.0)
    assert log.complete, log.failure
    assert [w.number for w in sim.data.warning] == [0] * len(sim.data.warning)
    assert np.all(np.isfinite(log.qpos[: log.n]))


def test_model_structure():
    sag, full = build_model(P, "sagittal"), build_model(P, "3d")
    assert (sag.model.nq, sag.model.nu, sag.n_legs) == (3 + 2 * 3, 3, 3)     # x, z, pitch + hip and spring per leg
    assert (full.model.nq, full.model.nu, full.n_legs) == (7 + 2 * 6, 6, 6)
    # Same total mass in both; the sagittal legs are pairs
    assert sum(sag.model.body_mass) == pytest.approx(P.total_mass)
    assert sum(full.model.body_mass) == pytest.approx(P.total_mass)
    spring = sag.model.jnt_stiffness[mujoco.mj_name2id(sag.model, mujoco.mjtObj.mjOBJ_JOINT, "front_spring")]
    assert spring == pytest.approx(2 * P.leg.stiffness)
    # The robot file is apart from the scene: the floor is only in the scene
    assert "floor" not in sag.robot_xml and "floor" in sag.scene_xml


@pytest.mark.parametrize("kind", ["sagittal", "3d"])
@pytest.mark.parametrize("tilt", [0.0, LEG_SETS["four-bar"]["leg.compliance_angle"]])
def test_static_compression_is_mg_cos_tilt_over_nk(kind, tilt):
    """Standing on straight legs, each spring carries its share of the weight's component along its axis."""
    p = P.with_overrides({"leg.compliance_angle": tilt})
    sim = Simulation(p, kind)
    log = sim.run(HoldPosture(), 2.0)
    sprung = p.body.mass + 6 * (p.leg.mass - p.leg.toe_mass)
    expected = sprung * p.sim.gravity * math.cos(tilt) / (6 * p.leg.stiffness)
    compression = log.qpos[log.n - 1, sim.robot.spring_qpos]
    np.testing.assert_allclose(compression, expected, rtol=0.02 if tilt == 0 else 0.03)   # tilted: legs differ by 2.2 %
    assert log.body_pose()["z_m"][-1] == pytest.approx(sim.robot.standing_height(), abs=1e-4)


def test_toes_do_not_creep_under_static_load_with_splayed_legs():
    """Front legs forward, rear legs back: the toes push outwards and static friction must hold them."""
    angles = np.radians([-15, 0, 15, -15, 0, 15])
    sim = Simulation(P, "sagittal")
    start = InitialState(hip_angles=tuple(np.radians([-15, 0, 15])), height=P.leg.length * np.cos(np.radians(15)) - 0.006)
    log = sim.run(HoldPosture(angles), 3.0, initial=start)
    toes = log.toe_positions()[500:]          # after settling
    drift = np.abs(toes[-1, :, 0] - toes[0, :, 0])
    assert np.all(log.contact()[500:]) and drift.max() < 1e-4, drift


@pytest.mark.parametrize("kind", ["sagittal", "3d"])
def test_no_chatter_at_impact(kind):
    """The contact model: a radial leg's toe touches down once and stays down through the stance, one contact
    interval per leg. (A tilted four-bar leg's toe must slide as its spring compresses and flickers for a
    sample or two at impact and at liftoff; gait analysis merges such gaps, ``gait.MIN_FLIGHT``.)"""
    sim = Simulation(P.with_overrides({"leg.compliance_angle": 0.0}), kind)
    drop, log = run_drop(sim, HoldPosture(), height=0.25, pitch=0.0, leg_angle=0.0)
    contact = log.contact()
    for j in range(sim.robot.n_legs):
        touchdowns = np.count_nonzero(np.diff(contact[:, j].astype(int)) == 1)
        assert touchdowns == 1, (sim.robot.leg_names[j], touchdowns)


@pytest.mark.parametrize("kind", ["sagittal", "3d"])
def test_the_gyro_read_at_the_control_instant_is_the_body_rate_mujoco_senses(kind):
    """The runner hands the in-loop gyro qvel at the body_rate_dofs: the body's angular velocity in body axes,
    which is what MuJoCo's gyro at the body origin reads for the same state (any attitude, any rates)."""
    rob = build_model(RobotParams(), kind)
    data = mujoco.MjData(rob.model)
    rng = np.random.default_rng(4)
    rob.set_standing(data, height=0.4, pitch=0.3)
    if kind == "3d":
        q = rng.normal(size=4)
        data.qpos[3:7] = q / np.linalg.norm(q)           # a general attitude
    data.qvel[:] = rng.normal(size=rob.model.nv)
    mujoco.mj_forward(rob.model, data)
    dofs, axes = rob.body_rate_dofs
    rate = np.zeros(3)
    rate[axes] = data.qvel[dofs]
    np.testing.assert_allclose(rate, data.sensordata[rob.imu_adr:rob.imu_adr + 3], atol=1e-12)


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_a_sliding_stand_stops_in_coulombs_distance(mu):
    """ground.friction replaces the preset's: the standing robot released at 0.8 m/s slides on its toes to rest in
    v^2 / (2 mu g), Coulomb's law (its normal force is its weight)."""
    params = P.with_overrides({"ground.friction": mu})
    sim = Simulation(params, "sagittal")
    floor = mujoco.mj_name2id(sim.robot.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert sim.robot.model.geom_friction[floor, 0] == pytest.approx(mu)
    log = sim.run(HoldPosture(), 0.5, initial=InitialState(forward_speed=0.8))
    at_rest = int(np.argmax(log.body_pose()["vx_mps"] < 0.02))
    assert at_rest > 0
    distance = log.forward_position[at_rest] - log.forward_position[0]
    assert distance == pytest.approx(0.8 ** 2 / (2 * mu * params.sim.gravity), rel=0.02)
