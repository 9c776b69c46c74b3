"""Compile the generated MJCF and index the parts the simulation needs."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from rhex.model.kinds import MODEL_KINDS, ModelKind, model_kind
from rhex.model.robot import END_STOP_MARGIN, robot_mjcf
from rhex.model.scene import ROBOT_FILE, scene_mjcf
from rhex.model.terrain import Terrain, parse_terrain
from rhex.params import RobotParams

__all__ = ["MODEL_KINDS", "RobotModel", "build_model"]


@dataclass
class RobotModel:
    """A compiled model with the addresses of its hips, springs, toes and body."""

    kind: ModelKind
    params: RobotParams
    model: mujoco.MjModel
    robot_xml: str
    scene_xml: str
    leg_names: tuple[str, ...]
    motor_to_joint: np.ndarray   # (6,) model-leg index driven by each motor
    hip_qpos: np.ndarray         # (n_legs,) qpos addresses of the hip hinges
    hip_dof: np.ndarray          # (n_legs,) dof addresses of the hip hinges
    spring_qpos: np.ndarray      # (n_legs,) qpos addresses of the leg springs
    spring_dof: np.ndarray
    toe_geoms: np.ndarray        # (n_legs,) geom ids of the toes
    body_geom: int
    ground_geoms: np.ndarray     # the ground's geoms (the floor plane, or a terrain's: rhex.model.terrain)
    terrain: Terrain
    body_id: int
    imu_adr: int                 # sensordata address of the body gyro (3 values), then accelerometer (3)

    @property
    def n_legs(self) -> int:
        return len(self.leg_names)

    @property
    def motor_hip_qpos(self) -> np.ndarray:
        """(6,) qpos address of the hip angle each motor drives."""
        return self.hip_qpos[self.motor_to_joint]

    @property
    def body_rate_dofs(self) -> tuple[np.ndarray, np.ndarray]:
        """(qvel addresses, body axes) of the body's angular velocity in body axes, what a gyro at the body's
        origin reads: the sagittal body turns only in pitch (y); a free joint's angular velocity is in body axes."""
        return np.array(self.kind.rate_dofs), np.array(self.kind.rate_axes)

    @property
    def height_qpos(self) -> int:
        """qpos address of the body's height (z)."""
        return self.kind.z_qpos

    def legs_damping(self) -> np.ndarray:
        """(n_legs,) damping of each model leg's spring, N*s/m (a sagittal leg is a pair)."""
        return self.model.dof_damping[self.spring_dof].copy()

    def static_compression(self) -> float:
        """Spring compression when standing still on straight legs: m*g*cos(tilt)/(n*k), m the mass above
        the springs and tilt the spring axis's tilt (``leg.compliance_angle``): each spring carries its
        share of the weight's component along its axis."""
        p = self.params
        return p.sprung_mass * p.sim.gravity * math.cos(p.leg.compliance_angle) / p.total_stiffness

    def standing_height(self) -> float:
        """Body centre height standing still on straight legs: the leg length less the toe's rise,
        the static compression times cos(tilt)."""
        p = self.params
        return p.leg.length - self.static_compression() * math.cos(p.leg.compliance_angle)

    def set_standing(self, data: mujoco.MjData, *, hip_angles: np.ndarray | float = 0.0, height: float | None = None,
                     pitch: float = 0.0, velocity: tuple[float, float] = (0.0, 0.0), pitch_rate: float = 0.0) -> None:
        """Put the robot upright with hips at ``hip_angles`` (rad, per model leg); ``height`` is the body
        centre above the floor (default: resting on its compressed springs at zero leg angle; given, the
        unloaded springs rest on their extension stops, ``END_STOP_MARGIN`` short of full extension)."""
        mujoco.mj_resetData(self.model, data)
        q = np.broadcast_to(np.asarray(hip_angles, dtype=float), (self.n_legs,))
        compression = self.static_compression() if height is None else END_STOP_MARGIN
        z = self.standing_height() if height is None else height
        data.qpos[self.hip_qpos] = q
        data.qpos[self.spring_qpos] = compression
        if self.kind.planar:
            data.qpos[0:3] = (0.0, z, pitch)
            data.qvel[0:3] = (velocity[0], velocity[1], pitch_rate)
        else:
            data.qpos[0:3] = (0.0, 0.0, z)
            data.qpos[3:7] = (np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0)
            data.qvel[0:3] = (velocity[0], 0.0, velocity[1])
            data.qvel[3:6] = (0.0, pitch_rate, 0.0)
        mujoco.mj_forward(self.model, data)


def build_model(params: RobotParams, kind: str | ModelKind = "sagittal") -> RobotModel:
    """Generate the robot and scene MJCF for ``kind`` ('sagittal' or '3d') and compile them."""
    kind = model_kind(kind)
    robot_xml = robot_mjcf(params, kind)
    scene_xml, assets = scene_mjcf(params)
    model = mujoco.MjModel.from_xml_string(scene_xml, assets={ROBOT_FILE: robot_xml.encode(), **assets})
    legs = kind.leg_names

    def jnt(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def geom(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)

    hips = [jnt(f"{n}_hip") for n in legs]
    springs = [jnt(f"{n}_spring") for n in legs]
    gyro = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "body_gyro")
    accel = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "body_accelerometer")
    assert model.sensor_adr[accel] == model.sensor_adr[gyro] + 3, "the accelerometer must follow the gyro"
    return RobotModel(
        kind=kind, params=params, model=model, robot_xml=robot_xml, scene_xml=scene_xml, leg_names=legs,
        motor_to_joint=kind.motor_joint(),
        hip_qpos=model.jnt_qposadr[hips].copy(), hip_dof=model.jnt_dofadr[hips].copy(),
        spring_qpos=model.jnt_qposadr[springs].copy(), spring_dof=model.jnt_dofadr[springs].copy(),
        toe_geoms=np.array([geom(f"{n}_toe") for n in legs]), body_geom=geom("body"),
        ground_geoms=np.array([g for g in range(model.ngeom) if (model.geom(g).name or "").startswith("floor")]),
        terrain=parse_terrain(params.ground.terrain),
        body_id=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "body"),
        imu_adr=int(model.sensor_adr[gyro]),
    )
