"""An environment's picture: MuJoCo's offscreen renderer (:class:`mujoco.Renderer`, on EGL where there is no
display), seen from the robot's right side by a camera that follows its body. Each leg is drawn from its hip to
its toe (the model's own leg visual is the link alone, which a compressed spring pushes through the toe), and a
toe on the ground is green, as in the run videos.

MuJoCo picks its OpenGL platform once, when first imported: :mod:`rhex.envs` sets ``MUJOCO_GL=egl`` (if unset)
before it imports MuJoCo.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rhex.model import RobotModel
from rhex.simulation import BodyState

CAMERA_DISTANCE = 1.2          # m from the body (the 0.4 m body and a stride either side of it in view)
CAMERA_ELEVATION = -10.0       # deg: a little above the body, looking down
QUALITY = (0, 1024)            # (offsamples, shadowsize): no multisampling, a small shadow map, for software GL
CONTACT_RGBA = (0.1, 0.85, 0.2, 1.0)       # a toe on the ground


class SideView:
    """Frames of one robot model's state, ``width`` x ``height`` pixels (at most the scene's offscreen buffer)."""

    def __init__(self, robot: RobotModel, width: int, height: int):
        self.robot = robot
        model = robot.model
        model.vis.quality.offsamples, model.vis.quality.shadowsize = QUALITY
        self.data = mujoco.MjData(model)
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:      # MuJoCo's own FatalError, or the GL platform's import or runtime error
            raise RuntimeError(f"cannot render offscreen ({type(exc).__name__}: {exc}); MuJoCo needs an OpenGL "
                               f"context: MUJOCO_GL=egl (set before MuJoCo is first imported) with EGL's "
                               f"libraries installed") from None
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self.option = mujoco.MjvOption()
        visual = int(np.flatnonzero(model.geom_group == 2)[0])          # the leg link's visual
        self.option.geomgroup[2] = False
        self.leg = float(model.geom_size[visual, 0]), model.geom_rgba[visual].copy()
        self.hips = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_leg") for leg in robot.leg_names]
        self.toe_rgba = model.geom_rgba[robot.toe_geoms].copy()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.azimuth, self.camera.elevation, self.camera.distance = 90.0, CAMERA_ELEVATION, CAMERA_DISTANCE

    def frame(self, qpos: np.ndarray) -> np.ndarray:
        """The robot posed at ``qpos``: a new (height, width, 3) uint8 RGB array."""
        robot, model, data = self.robot, self.robot.model, self.data
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        down = BodyState(robot, data.qpos, data.qvel, data.geom_xpos).toe_clearance <= 0.0
        model.geom_rgba[robot.toe_geoms] = np.where(down[:, None], CONTACT_RGBA, self.toe_rgba)
        self.camera.lookat[:] = data.xpos[robot.body_id]
        self.renderer.update_scene(data, self.camera, self.option)
        scene, (radius, rgba) = self.renderer.scene, self.leg
        for hip, toe in zip(data.xpos[self.hips], data.geom_xpos[robot.toe_geoms]):
            if scene.ngeom < scene.maxgeom:
                geom = scene.geoms[scene.ngeom]
                mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9), rgba)
                mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, hip, toe)
                scene.ngeom += 1
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()
