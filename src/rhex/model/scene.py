"""The scene around the robot: physics options and the ground, its terrain (:mod:`rhex.model.terrain`) with
its surface preset (§4.7)."""

from __future__ import annotations

import math

import numpy as np

from rhex.model import terrain as ground
from rhex.model.surfaces import SURFACES
from rhex.params import RobotParams

ROBOT_FILE = "robot.xml"
HFIELD_FILE = "rough.bin"


def scene_mjcf(params: RobotParams) -> tuple[str, dict[str, bytes]]:
    """MJCF text of the scene, and its assets besides ``robot.xml`` (which it includes; a rough terrain's height
    field). The ground's geoms are named ``floor``, ``floor_1``, ...: a plane for flat ground, boxes for a slope
    or a step, a height field for rough ground.

    Contact model: elliptic friction cones with ``impratio = 10`` (MuJoCo's
    recommendation against slip under static load), condim 3 at the toes; the
    floor has priority, so its surface preset sets friction (or ``ground.friction``) and softness.

    Integrator: ``implicitfast`` (semi-implicit Euler with the joint dampers
    implicit) at 0.5 ms. In ballistic flight it loses exactly ``g^2 dt / 2``
    of energy per kg per second, 0.024 J/(kg s): 0.06 % of the robot's energy
    over a 100 ms pronking flight (§4.5), and nothing else is lost or gained
    (tests/foundation/test_physics.py checks both). RK4 would make flight exact but costs
    4x per step, too slow for the 40x real-time target of the runner.
    """
    s = SURFACES[params.ground.surface]
    friction = s.friction if params.ground.friction is None else params.ground.friction
    surface = (f'material="floor" priority="1" condim="3" contype="1" conaffinity="0" '
               f'friction="{friction:.6g} 0.005 0.0001" solref="{s.solref[0]:.6g} {s.solref[1]:.6g}" '
               f'solimp="{s.solimp[0]:.6g} {s.solimp[1]:.6g} {s.solimp[2]:.6g}"')
    floors, hfield, assets = _ground(ground.parse_terrain(params.ground.terrain), surface)
    return f"""<mujoco model="rhex_scene">
  <include file="{ROBOT_FILE}"/>
  <option timestep="{params.sim.timestep:.6g}" integrator="implicitfast" gravity="0 0 {-params.sim.gravity:.6g}"
          cone="elliptic" impratio="10">
    <flag energy="enable"/>
  </option>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.55 0.5" rgb2="0.45 0.45 0.4" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>{hfield}
  </asset>
  <worldbody>
    <light pos="0 -1 3" dir="0 0.3 -1" directional="true"/>
{floors}
  </worldbody>
</mujoco>
""", assets


def _ground(terrain: ground.Terrain, surface: str) -> tuple[str, str, dict[str, bytes]]:
    """The ground's geoms, a height-field asset line (or "") and the asset files, for ``terrain``."""
    def box(name: str, x0: float, x1: float, top: float, angle: float = 0.0) -> str:
        """A box whose top face runs from ``(x0, top)`` for ``x1 - x0`` along x, tilted up by ``angle``."""
        half = (x1 - x0) / (2 * math.cos(angle))
        cx = x0 + half * math.cos(angle) + ground.DEPTH / 2 * math.sin(angle)
        cz = top + half * math.sin(angle) - ground.DEPTH / 2 * math.cos(angle)
        return (f'    <geom name="{name}" type="box" size="{half:.15g} {ground.HALF_WIDTH:g} {ground.DEPTH / 2:g}" '
                f'pos="{cx:.15g} 0 {cz:.15g}" euler="0 {-angle:.15g} 0" {surface}/>')     # radians (robot.xml's compiler)

    if terrain.kind == "flat":
        return f'    <geom name="floor" type="plane" size="0 0 0.05" {surface}/>', "", {}
    start = -ground.BEHIND
    if terrain.kind == "slope":
        return (box("floor", start, ground.SLOPE_START, 0.0) + "\n"
                + box("floor_1", ground.SLOPE_START, ground.LENGTH, 0.0, terrain.angle)), "", {}
    if terrain.kind == "step":
        return (box("floor", start, terrain.x, 0.0) + "\n"
                + box("floor_1", terrain.x, ground.LENGTH, terrain.rise)), "", {}
    grid = terrain.grid()
    low, high = float(grid.min()), float(grid.max())
    rows, cols = grid.shape
    data = np.concatenate([np.array([rows, cols], dtype=np.int32).view(np.float32),
                           ((grid - low) / (high - low)).astype(np.float32).ravel()])
    half_x, half_y = (cols - 1) * ground.CELL / 2, (rows - 1) * ground.CELL / 2
    asset = (f'\n    <hfield name="rough" file="{HFIELD_FILE}" '
             f'size="{half_x:.9g} {half_y:.9g} {high - low:.9g} {ground.DEPTH:g}"/>')
    geom = (f'    <geom name="floor" type="hfield" hfield="rough" pos="{start + half_x:.9g} 0 {low:.9g}" {surface}/>')
    return geom, asset, {HFIELD_FILE: data.tobytes()}
