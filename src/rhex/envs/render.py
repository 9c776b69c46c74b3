"""An environment's picture: the robot from its right side (:class:`rhex.model.side_view.SideView`), the camera
following its body, a toe on the ground green (as in the run videos).

MuJoCo picks its OpenGL platform once, when first imported: :mod:`rhex.envs` sets ``MUJOCO_GL=egl`` (if unset)
before it imports MuJoCo.
"""

from __future__ import annotations

import numpy as np

from rhex.model import RobotModel
from rhex.model.side_view import SideView as _Camera
from rhex.simulation import BodyState

CAMERA_DISTANCE = 1.2          # m from the body (the 0.4 m body and a stride either side of it in view)


class SideView:
    """Frames of one robot model's state, ``width`` x ``height`` pixels (at most the scene's offscreen buffer)."""

    def __init__(self, robot: RobotModel, width: int, height: int):
        self.robot = robot
        self.camera = _Camera(robot, width, height, CAMERA_DISTANCE)

    def frame(self, qpos: np.ndarray) -> np.ndarray:
        """The robot posed at ``qpos``: a new (height, width, 3) uint8 RGB array."""
        data = self.camera.pose(qpos)
        down = BodyState(self.robot, data.qpos, data.qvel, data.geom_xpos).toe_clearance <= 0.0
        return self.camera.frame(down, data.xpos[self.robot.body_id])

    def close(self) -> None:
        self.camera.close()
