"""The terrain in the scene (rhex.model.terrain): its geoms are the ground its height function describes,
the robot starts on level ground, and bad terrain texts are refused with the forms allowed."""

import math

import mujoco
import numpy as np
import pytest

from rhex.errors import InputError
from rhex.model import build_model
from rhex.model.terrain import CELL, SLOPE_START, parse_terrain
from rhex.params import RobotParams

TERRAINS = ["flat", "slope:5", "slope:-8", "step:2@1.5", "step:-3@2", "rough:1:4"]


def ray_height(robot, x: float, y: float) -> float:
    """The height of the ground under (x, y) by a ray cast down onto the ground's geoms (MuJoCo's geometry)."""
    m, d = robot.model, mujoco.MjData(robot.model)
    mujoco.mj_forward(m, d)
    geomid = np.zeros(1, dtype=np.int32)
    group = np.zeros(6, dtype=np.uint8)
    group[:] = 1
    top = 10.0                                         # above every terrain within 20 m
    dist = mujoco.mj_ray(m, d, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]), group, 1, robot.body_id,
                         geomid)
    assert geomid[0] in robot.ground_geoms
    return top - dist


@pytest.mark.parametrize("text", TERRAINS)
def test_the_ground_is_where_the_terrain_says(text):
    params = RobotParams().with_overrides({"ground.terrain": text})
    robot = build_model(params, "3d")
    rng = np.random.default_rng(0)
    xs, ys = rng.uniform(-1.5, 20.0, 40), rng.uniform(-0.5, 0.5, 40)
    # exact, but for the height field's float32 storage
    tolerance = 1e-8 if text.startswith("rough") else 1e-9
    for x, y in zip(xs, ys):
        assert ray_height(robot, x, y) == pytest.approx(float(robot.terrain.height(x, y)), abs=tolerance), (x, y)
    assert abs(robot.terrain.height(0.0, 0.0)) < 1e-8 and abs(ray_height(robot, 0.0, 0.0)) < 1e-8    # level start


def test_the_slope_and_the_step_rise_as_given():
    slope = parse_terrain("slope:5")
    assert slope.height(SLOPE_START + 10.0) == pytest.approx(10.0 * math.tan(math.radians(5)))
    step = parse_terrain("step:-2@3")
    assert step.height(2.99) == 0.0 and step.height(3.0) == pytest.approx(-0.02)


def test_rough_ground_has_its_rms_on_cells_of_2_cm_and_is_seeded():
    rough = parse_terrain("rough:1.5:2")
    grid = rough.grid()
    x = -2.0 + CELL * np.arange(grid.shape[1])
    assert grid[:, x >= 1.0].std() == pytest.approx(0.015, rel=1e-9)     # the RMS asked, where fully faded in
    assert np.all(grid[:, x <= 0.5] == 0.0)                               # level around the start
    assert np.array_equal(grid, parse_terrain("rough:1.5:2").grid())
    assert not np.array_equal(grid, parse_terrain("rough:1.5:3").grid())


@pytest.mark.parametrize("text, words", [
    ("hill", "is not a terrain"), ("slope:x", "not of the form"), ("slope:45", "-30 to 30 deg"),
    ("step:2@0.1", "0.5 to 60 m"), ("step:0@2", "not 0"), ("rough:0", "more than 0"), ("flat:2", "no value"),
])
def test_bad_terrains_are_refused_with_the_forms_allowed(text, words):
    with pytest.raises(InputError) as error:
        RobotParams().with_overrides({"ground.terrain": text})
    assert words in str(error.value) and "allowed: flat, slope:DEG, step:HEIGHT_CM@X_M" in str(error.value)
