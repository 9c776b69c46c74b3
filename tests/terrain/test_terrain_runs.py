"""Pronking over terrain: the log's toe contacts (the analyses' view, rhex.simulation.log) are MuJoCo's own
contacts of the same states, on every terrain; and the slope's and the step's ground heights show in the run."""

import mujoco
import numpy as np
import pytest

from rhex.control.pronk import PronkController
from rhex.params import LEG_SETS, RobotParams
from rhex.simulation import Simulation

P = RobotParams().with_overrides(LEG_SETS["four-bar"])


def engine_contacts(log, rows) -> np.ndarray:
    """(len(rows), n_legs) bool: MuJoCo finds a toe-ground contact in the logged state."""
    rob = log.robot
    m, d = rob.model, mujoco.MjData(rob.model)
    toes, ground = list(rob.toe_geoms), set(rob.ground_geoms.tolist())
    out = np.zeros((len(rows), rob.n_legs), dtype=bool)
    for n, k in enumerate(rows):
        log.load_row(k, d)
        mujoco.mj_forward(m, d)
        for c in d.contact[: d.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            for j, toe in enumerate(toes):
                if toe in pair and pair - {toe} <= ground and c.dist <= 0.0:
                    out[n, j] = True
    return out


@pytest.mark.parametrize("terrain", ["step:2@1", "slope:-5", "rough:1:1"])
def test_the_logs_toe_contacts_are_the_engines(terrain):
    params = P.with_overrides({"ground.terrain": terrain})
    log = Simulation(params, "sagittal").run(PronkController(params), 4.0)
    rows = np.arange(500, log.n, 3)
    logged, engine = log.contact()[rows], engine_contacts(log, rows)
    assert logged.any() and (~logged).any()                                # stances and flights
    # boxes: MuJoCo's own distance; rough ground: the distance to the nearest of the height field's triangles
    assert np.array_equal(logged, engine)


def test_a_pronk_climbs_the_step_and_its_stances_are_on_it():
    params = P.with_overrides({"ground.terrain": "step:2@1"})
    log = Simulation(params, "sagittal").run(PronkController(params), 7.0)      # ~1 m by 5 s, then ~0.9 m/s
    toes, contact = log.toe_positions(), log.contact()
    on_step = contact & (toes[:, :, 0] > 1.05)
    assert on_step.any() and log.forward_position[-1] > 1.5
    # a toe in stance on the step stands 2 cm higher: its centre a toe radius (and its sinking) above 2 cm
    heights = toes[:, :, 2][on_step] - params.leg.toe_radius
    assert np.median(heights) == pytest.approx(0.02, abs=1e-3)
