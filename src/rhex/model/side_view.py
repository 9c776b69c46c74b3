"""A robot model seen from its right side (MuJoCo's offscreen renderer, :class:`mujoco.Renderer`): what the run
videos (:mod:`rhex.viewing.video`) and the environments (:mod:`rhex.envs`) draw.

Each leg is drawn from its hip to its toe: the model's own leg visual (geom group 2) is the link alone, which a
compressed spring pushes through the toe and the floor. A toe on the ground is drawn green. The quality settings
suit software OpenGL (no multisampling, a 1024-pixel shadow map, no floor reflection). MuJoCo picks its OpenGL
platform when first imported: offscreen with no display needs ``MUJOCO_GL=egl`` set before then.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rhex.model.build import RobotModel

CONTACT_RGBA = (0.1, 0.85, 0.2, 1.0)       # a toe on the ground (nothing else in the scene is this green)
QUALITY = (0, 1024)                        # (offsamples, shadowsize)
ELEVATION = -10.0                          # deg: a little above the body, looking down


class SideView:
    """Frames of one robot model, ``width`` x ``height`` pixels, from a camera ``distance`` m from the point it looks
    at, on the robot's right."""

    def __init__(self, robot: RobotModel, width: int, height: int, distance: float):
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
        self.leg_radius, self.leg_rgba = float(model.geom_size[visual, 0]), model.geom_rgba[visual].copy()
        self.hips = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_leg") for leg in robot.leg_names]
        self.toe_rgba = model.geom_rgba[robot.toe_geoms].copy()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.azimuth, self.camera.elevation, self.camera.distance = 90.0, ELEVATION, distance

    def pose(self, qpos: np.ndarray) -> mujoco.MjData:
        """Pose the model at ``qpos`` (kinematics only); its data, for the caller to read positions from."""
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.robot.model, self.data)
        mujoco.mj_camlight(self.robot.model, self.data)
        return self.data

    def frame(self, contact: np.ndarray, lookat: np.ndarray) -> np.ndarray:
        """The posed robot (:meth:`pose`) with the toes in ``contact`` (per model leg) green, the camera looking at
        ``lookat``: a new (height, width, 3) uint8 RGB array."""
        robot, model, data = self.robot, self.robot.model, self.data
        model.geom_rgba[robot.toe_geoms] = np.where(np.asarray(contact)[:, None], CONTACT_RGBA, self.toe_rgba)
        self.camera.lookat[:] = lookat
        self.renderer.update_scene(data, self.camera, self.option)
        scene = self.renderer.scene
        for hip, toe in zip(data.xpos[self.hips], data.geom_xpos[robot.toe_geoms]):
            if scene.ngeom >= scene.maxgeom:
                break
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9),
                                self.leg_rgba)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, self.leg_radius, hip, toe)
            scene.ngeom += 1
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()
