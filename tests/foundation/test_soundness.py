"""Conservation and constraints over whole runs: the springs' end stops hold, and every joule of hip work is
paid for by the battery (issue: physical soundness)."""

import numpy as np
import pytest
from conftest import RandomDuty

from rhex.actuation import ENERGY_TERMS
from rhex.control import HoldPosture
from rhex.control.pronk import PronkController
from rhex.control.tripod import TripodWalk
from rhex.experiments.drop_test import drop_log
from rhex.params import load_params
from rhex.simulation import Simulation

FOUR_BAR = load_params(legs="four-bar")
RADIAL = load_params()
SOFTNESS = 0.5e-3     # m: what the end stops' soft constraint may overshoot


@pytest.fixture(scope="module")
def pronk_log():
    return Simulation(FOUR_BAR, "sagittal").run(PronkController(FOUR_BAR, start_time=0.2), 4.0)


@pytest.fixture(scope="module")
def walk_log():
    return Simulation(RADIAL, "3d").run(TripodWalk(RADIAL, start_time=0.2), 3.0)


@pytest.fixture(scope="module")
def random_log():
    """A new random duty every period makes the current, so the torque, differ between a period's two physics
    substeps, which the 1 ms log cannot resolve: this run takes one 1 ms substep per period, so the log's torque
    and angle are the substep's own."""
    coarse = RADIAL.with_overrides({"sim.timestep": 0.001})
    return Simulation(coarse, "sagittal", seed=1).run(RandomDuty(amplitude=1.0, seed=2), 2.0)


def compression(log):
    return log.qpos[: log.n][:, log.robot.spring_qpos]


def hip_work(log):
    """Torque x the hip angle actually turned, summed over the run: the work the motors did on the mechanism."""
    rob, n = log.robot, log.n
    torque = np.zeros((n, rob.n_legs))
    np.add.at(torque.T, rob.motor_to_joint, log.motor[:n, 2].T)
    turned = np.diff(log.qpos[:n][:, rob.hip_qpos], axis=0)
    return float((torque[:-1] * turned).sum())


def run_energy(log):
    """The plant's energies (J) over rows 0 .. n-2, whose periods end inside the logged states."""
    return dict(zip(ENERGY_TERMS, log.energy[log.n - 2]))


@pytest.mark.parametrize("which", ["pronk", "walk", "random"])
def test_hip_work_is_what_the_plant_paid_for(which, request):
    log = request.getfixturevalue(f"{which}_log")
    assert log.complete
    work, e = hip_work(log), run_energy(log)
    assert abs(work) > 5.0                                  # the hips really worked
    assert abs(work - e["mechanical"]) <= 0.01 * abs(work)
    # The battery's energy closes into the mechanical output, the copper, the winding's field and the
    # constant load; the field's share is tiny, so the three named terms alone close within 1 %.
    assert e["battery"] == pytest.approx(e["mechanical"] + e["copper"] + e["winding"] + e["constant"], rel=1e-9)
    assert e["battery"] == pytest.approx(e["mechanical"] + e["copper"] + e["constant"], rel=0.01)
    # and the logged power is the battery's energy per second
    assert log.scalars[: log.n - 1, 3].sum() * log.period == pytest.approx(e["battery"], rel=1e-9)


@pytest.mark.parametrize("which", ["pronk", "walk"])
def test_springs_stay_between_their_end_stops(which, request):
    log = request.getfixturevalue(f"{which}_log")
    c = compression(log)
    assert c.min() >= -SOFTNESS
    assert c.max() <= log.robot.params.leg.travel + SOFTNESS


def test_a_50_cm_drop_stays_between_the_stops():
    """From 50 cm (39 J, which linear springs alone would take 83 mm to store) the legs compress 72 mm of their
    80 mm travel."""
    log = drop_log(Simulation(RADIAL, "sagittal"), HoldPosture(), height=0.5, leg_angle=0.0)
    c = compression(log)
    assert 0.06 < c.max() <= RADIAL.leg.travel + SOFTNESS
    assert c.min() >= -SOFTNESS


def test_the_compression_stop_takes_what_the_springs_cannot():
    """With 50 mm of travel the same drop reaches the compression stop, which stops the whole robot arriving at
    about 2 m/s within 1 mm (measured 0.7 mm past it: the soft constraint's 1 ms at that speed)."""
    short = RADIAL.with_overrides({"leg.travel": 0.05})
    log = drop_log(Simulation(short, "sagittal"), HoldPosture(), height=0.5, leg_angle=0.0)
    c = compression(log)
    assert short.leg.travel - 1e-3 < c.max() < short.leg.travel + 1e-3
    assert log.body_clearance().min() > 0.0


def test_a_shorter_travel_changes_a_run_that_reaches_it(pronk_log):
    assert compression(pronk_log).max() > 0.02                              # the default pronk compresses > 20 mm
    short = FOUR_BAR.with_overrides({"leg.travel": 0.02})
    log = Simulation(short, "sagittal").run(PronkController(short, start_time=0.2), 4.0)
    assert compression(log).max() <= 0.02 + SOFTNESS
    assert not np.array_equal(log.qpos[: log.n], pronk_log.qpos[: log.n])
