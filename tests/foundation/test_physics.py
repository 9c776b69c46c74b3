"""Flight conserves momentum and energy (§4.2); the drop test's stance time matches Eq. 20 and Table 8."""

import math

import mujoco
import numpy as np
import pytest

from rhex.experiments.drop_test import DropSettings, drop_test
from rhex.model import build_model, slip
from rhex.params import LEG_SETS, RobotParams

P = RobotParams()
RADIAL = P.with_overrides(LEG_SETS["radial"])              # the radial SLIP leg the closed forms describe
FOUR_BAR = P.with_overrides(LEG_SETS["four-bar"])


def toss(kind, duration):
    rob = build_model(P, kind)
    d = mujoco.MjData(rob.model)
    rob.set_standing(d, height=0.35, velocity=(1.0, 0.5), pitch_rate=0.3)
    mujoco.mj_subtreeVel(rob.model, d)
    e0, p0 = float(d.energy.sum()), d.subtree_linvel[rob.body_id].copy()
    mujoco.mj_step(rob.model, d, nstep=int(round(duration / P.sim.timestep)))
    mujoco.mj_forward(rob.model, d)
    mujoco.mj_subtreeVel(rob.model, d)
    return rob, d, e0, p0


@pytest.mark.parametrize("kind", ["sagittal", "3d"])
def test_flight_keeps_horizontal_momentum_and_energy(kind):
    """Over a 100 ms pronking flight (§4.5) energy holds within 0.1 % and horizontal momentum within 1e-6."""
    rob, d, e0, p0 = toss(kind, 0.1)
    assert d.ncon == 0
    assert d.subtree_linvel[rob.body_id][0] == pytest.approx(p0[0], rel=1e-6)
    assert abs(d.energy.sum() - e0) / e0 < 1e-3


def test_flight_energy_error_is_only_the_integrators_known_drift():
    """Semi-implicit Euler loses m g^2 dt t / 2 in ballistic flight; the model loses exactly that, nothing else."""
    duration = 0.25
    rob, d, e0, _ = toss("sagittal", duration)
    mass = sum(rob.model.body_mass)
    drift = -mass * P.sim.gravity ** 2 * P.sim.timestep * duration / 2
    assert d.energy.sum() - e0 == pytest.approx(drift, rel=1e-3)


def test_radial_leg_drop_stance_time_matches_eq20_and_the_damped_spring_mass():
    """Eq. 20 and the damped spring-mass with gravity describe a radial leg (Fig. 35's SLIP)."""
    result = drop_test(RADIAL, DropSettings(drops=5))
    stance = np.array(result.stance_time_ms["per_drop"])
    eq20 = slip.stance_time(P.total_mass, 6 * P.leg.stiffness) * 1e3
    assert result.eq20_ms == pytest.approx(eq20)
    assert abs(stance.mean() - eq20) / eq20 < 0.05                    # measured +3.2 %
    assert np.all((stance >= 82) & (stance <= 94))                    # Table 8's range
    damped = np.array([d["damped_model_ms"] for d in result.drops])
    np.testing.assert_allclose(stance, damped, rtol=0.05)            # spring-mass with gravity and damping


def test_four_bar_leg_drop_stance_time_is_table8s():
    """The four-bar legs' drops: Table 8's mean within 5 % (measured 81.6 ms against 85.1 ms) and a spread
    like Table 8's 3.5 ms, as a straight leg's tilted spring axis lies near the friction cone's edge."""
    stance = np.array(drop_test(FOUR_BAR, DropSettings(drops=10)).stance_time_ms["per_drop"])
    assert abs(stance.mean() - 85.1) / 85.1 < 0.05
    assert 1.0 < stance.std() < 7.0                                   # measured 3.2 ms


def test_timestep_converges_on_stance_time():
    """dt and dt/2 agree on a radial leg's drop stance time within 2 % (measured 0.17 %). A four-bar leg held
    straight slips at its toe and only its statistics converge (see the README)."""
    fine = RADIAL.with_overrides({"sim.timestep": P.sim.timestep / 2})
    a = drop_test(RADIAL, DropSettings(drops=2)).stance_time_ms["per_drop"]
    b = drop_test(fine, DropSettings(drops=2)).stance_time_ms["per_drop"]
    np.testing.assert_allclose(a, b, rtol=0.02)


def test_slip_formulas_reproduce_the_thesis_numbers():
    assert slip.stance_time(8.0, 6 * 1900) * 1e3 == pytest.approx(83, abs=0.5)                  # Eq. 20
    assert math.degrees(slip.touchdown_angle(1.0, 0.083, 0.14)) == pytest.approx(17.2, abs=0.1)  # Eq. 21
    assert slip.top_speed(math.radians(25), 0.083, 0.14) == pytest.approx(1.47, abs=0.01)        # Eq. 22
    # Eq. 23 against a simulated flight: the robot thrown up returns to its height after sqrt(8 h / g)
    rob = build_model(P, "sagittal")
    d = mujoco.MjData(rob.model)
    rob.set_standing(d, height=0.4, velocity=(0.0, 0.6))
    apex = 0.6 ** 2 / (2 * P.sim.gravity)
    steps = 0
    while True:
        mujoco.mj_step(rob.model, d)
        steps += 1
        if d.qpos[1] < 0.4 and d.qvel[1] < 0:
            break
    assert steps * P.sim.timestep == pytest.approx(slip.flight_time(apex, P.sim.gravity), abs=2 * P.sim.timestep)
    # without damping the drop's stance has the closed form (pi + 2 atan(g / (omega v0))) / omega
    omega, v0 = math.sqrt(11400 / 8.0), math.sqrt(2 * 9.8062 * 0.2)
    undamped = (math.pi + 2 * math.atan(9.8062 / (omega * v0))) / omega
    assert slip.drop_stance_time(8.0, 11400, 1e-9, 9.8062, 0.2) == pytest.approx(undamped, rel=1e-6)
