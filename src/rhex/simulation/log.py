"""The run log: preallocated per-step blocks, turned into named SI columns for analysis and CSV.

Row k holds the state at ``t = k * period`` (before the period's command), the
command and plant output over ``[t, t + period)``, and the readings the
controller saw. Outside this package the plant's outputs are read by name
(``log.power``, ``log.bus_voltage``, ``log.motor_current``, ``log.hip_torque``, ...). Column names carry their unit (``_m``, ``_rad``, ``_radps``,
``_a``, ``_nm``, ``_v``, ``_w``). Angles in radians; pitch is the rotation
about the body's y (left) axis, positive nose down; hip angle as in
:mod:`rhex.control.interface`. Leg numbers 1-6 follow the thesis; the
``front``/``middle``/``rear`` columns of the sagittal model are its three
model legs, each standing for a left/right pair.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from rhex.actuation import ENERGY_TERMS
from rhex.errors import RunStopped
from rhex.model import RobotModel
from rhex.sensing.onboard import Encoders


GAP_MAX = 1.0     # m: clearances above this read as this (MuJoCo's distance query looks no further)
TRACK_CHORD = 0.1  # s: the 3D ground track's chords (chosen: turning at 20 deg/s, each reads its arc 2e-4 short)


@dataclass
class RunLog:
    """One robot's run, row by row (module docstring); a batch's logs are views of its :class:`BatchLog`."""

    robot: RobotModel
    period: float
    qpos: np.ndarray
    qvel: np.ndarray
    motor: np.ndarray           # (n, 3, 6): duty, mean current A, mean hip torque N*m per motor
    scalars: np.ndarray         # (n, 5): time s, bus voltage V, battery current A, power W, measured bus voltage V
    energy: np.ndarray          # (n, 5) J, cumulative to the end of row k's period, in the order of
                                # rhex.actuation.ENERGY_TERMS: battery = mechanical + copper + winding + constant
    leg_state: np.ndarray       # (n, 6) controller state code per leg
    imu: np.ndarray             # (n, 6) true body angular velocity (rad/s, body frame) and accelerometer (m/s^2) at
                                # row k's time (the runner writes it after the period's first physics substep)
    n: int = 0
    failure: RunStopped | None = None
    _toes: np.ndarray | None = field(default=None, repr=False)
    _body_low: np.ndarray | None = field(default=None, repr=False)
    _toe_gap: np.ndarray | None = field(default=None, repr=False)

    def finish(self, n: int, failure: RunStopped | None) -> None:
        self.n = n
        self.failure = failure
        self._toes = None
        self._body_low = None
        self._toe_gap = None

    @property
    def complete(self) -> bool:
        return self.failure is None

    @property
    def duration(self) -> float:
        return self.n * self.period

    @property
    def time(self) -> np.ndarray:
        """(n,) start of each row's period, s."""
        return self.scalars[: self.n, 0]

    @property
    def bus_voltage(self) -> np.ndarray:
        """(n,) true bus voltage, the period's mean, V."""
        return self.scalars[: self.n, 1]

    @property
    def battery_current(self) -> np.ndarray:
        """(n,) battery current, the period's mean, A."""
        return self.scalars[: self.n, 2]

    @property
    def power(self) -> np.ndarray:
        """(n,) electrical power the battery delivers, the period's mean, W."""
        return self.scalars[: self.n, 3]

    @property
    def measured_bus_voltage(self) -> np.ndarray:
        """(n,) the bus voltage the robot computer read at the row's time, V."""
        return self.scalars[: self.n, 4]

    @property
    def duty(self) -> np.ndarray:
        """(n, 6) duty commanded to each motor over the period."""
        return self.motor[: self.n, 0]

    @property
    def motor_current(self) -> np.ndarray:
        """(n, 6) each motor's mean current over the period, A."""
        return self.motor[: self.n, 1]

    @property
    def hip_torque(self) -> np.ndarray:
        """(n, 6) each motor's mean hip torque over the period, N*m."""
        return self.motor[: self.n, 2]

    @property
    def hip_angle(self) -> np.ndarray:
        """(n, 6) true hip angle each motor drives, rad (a sagittal model leg's angle for both its motors)."""
        return self.qpos[: self.n][:, self.robot.motor_hip_qpos]

    @property
    def hip_speed(self) -> np.ndarray:
        """(n, 6) true hip speed each motor drives, rad/s."""
        return self.qvel[: self.n][:, self.robot.hip_dof[self.robot.motor_to_joint]]

    @property
    def leg_hip_angle(self) -> np.ndarray:
        """(n, n_legs) true hip angle of each model leg, rad."""
        return self.qpos[: self.n][:, self.robot.hip_qpos]

    @property
    def leg_hip_speed(self) -> np.ndarray:
        """(n, n_legs) true hip speed of each model leg, rad/s."""
        return self.qvel[: self.n][:, self.robot.hip_dof]

    @property
    def spring_compression(self) -> np.ndarray:
        """(n, n_legs) each model leg's spring compression, m (positive = compressed)."""
        return self.qpos[: self.n][:, self.robot.spring_qpos]

    @property
    def spring_speed(self) -> np.ndarray:
        """(n, n_legs) each model leg's spring compression rate, m/s."""
        return self.qvel[: self.n][:, self.robot.spring_dof]

    @property
    def forward_position(self) -> np.ndarray:
        """(n,) body centre's forward (x) position, m."""
        return self.qpos[: self.n, self.robot.kind.x_qpos]

    def travelled(self, start: int, stop: int) -> float:
        """How far (m) the body's centre went forward from row ``start`` to row ``stop`` - 1: along x on the
        sagittal model; in 3D along its ground track, each ``TRACK_CHORD`` of the horizontal path taken along the
        body's heading at the chord's start (a turning run's way, not its x; backwards counts negative)."""
        if not 0 <= start < stop <= self.n:
            raise ValueError(f"rows {start} to {stop} are not a window of the log's {self.n} rows")
        if self.robot.kind.planar or stop - start < 2:
            return float(self.qpos[stop - 1, self.robot.kind.x_qpos] - self.qpos[start, self.robot.kind.x_qpos])
        rows = np.unique(np.append(np.arange(start, stop, max(1, round(TRACK_CHORD / self.period))), stop - 1))
        pose = self.body_pose()
        yaw = pose["yaw_rad"][rows[:-1]]
        dx, dy = np.diff(pose["x_m"][rows]), np.diff(pose["y_m"][rows])
        return float(np.sum(dx * np.cos(yaw) + dy * np.sin(yaw)))

    @property
    def height(self) -> np.ndarray:
        """(n,) body centre's height, m."""
        return self.qpos[: self.n, self.robot.kind.z_qpos]

    @property
    def body_rate(self) -> np.ndarray:
        """(n, 3) the body's true angular velocity in body axes at each row's time, rad/s (the IMU site)."""
        return self.imu[: self.n, 0:3]

    @property
    def specific_force(self) -> np.ndarray:
        """(n, 3) what an ideal accelerometer at the IMU site reads (body axes), m/s^2."""
        return self.imu[: self.n, 3:6]

    @property
    def attitude_quaternion(self) -> np.ndarray:
        """(n, 4) the body's attitude, scalar first (w, x, y, z), MuJoCo's order (3D model only)."""
        adr = self.robot.kind.quat_qpos
        if adr is None:
            raise ValueError(f"the {self.robot.kind.name} model has no attitude quaternion (its body turns in pitch only)")
        return self.qpos[: self.n, adr:adr + 4]

    def load_row(self, k: int, data: mujoco.MjData) -> None:
        """Put row k's state (qpos, qvel) into ``data`` (for MuJoCo kinematics or dynamics of a logged row)."""
        data.qpos[:] = self.qpos[k]
        data.qvel[:] = self.qvel[k]

    def _kinematics(self) -> None:
        """Toe centres, and the toes' and the body box's clearance above the ground for every logged row (MuJoCo
        kinematics of qpos). On the flat floor a clearance is a height; on a slope or a step
        (:mod:`rhex.model.terrain`) it is MuJoCo's signed distance to the nearest of the ground's boxes; on rough
        ground, a toe's is its distance to the height field's triangles (:meth:`Terrain.sphere_clearance`)
        and the body's the lowest height above the ground of its corners and of points on its broad faces."""
        rob, m = self.robot, self.robot.model
        data = mujoco.MjData(m)
        half = m.geom_size[rob.body_geom]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        # rough ground: the body box's corners and a 9 x 5 grid on its bottom and top faces (a bump under a face)
        faces = np.array([[u, v, w] for u in np.linspace(-1, 1, 9) for v in np.linspace(-1, 1, 5) for w in (-1, 1)])
        probes = np.vstack([corners, faces * half])
        terrain = rob.terrain
        self._toes = np.empty((self.n, rob.n_legs, 3))
        self._toe_gap = np.empty((self.n, rob.n_legs))
        self._body_low = np.empty(self.n)
        body_at = np.empty((self.n, len(probes), 3)) if terrain.kind == "rough" else None
        for k in range(self.n):
            self.load_row(k, data)
            mujoco.mj_kinematics(m, data)
            self._toes[k] = data.geom_xpos[rob.toe_geoms]
            if terrain.flat:
                rot = data.geom_xmat[rob.body_geom].reshape(3, 3)
                self._body_low[k] = data.geom_xpos[rob.body_geom, 2] + (corners @ rot.T)[:, 2].min()
                self._toe_gap[k] = self._toes[k, :, 2] - rob.params.leg.toe_radius
            elif body_at is not None:                    # rough ground: measured for every row at once, below
                body_at[k] = data.geom_xpos[rob.body_geom] + probes @ data.geom_xmat[rob.body_geom].reshape(3, 3).T
            else:
                self._body_low[k] = min(mujoco.mj_geomDistance(m, data, rob.body_geom, g, GAP_MAX, None)
                                        for g in rob.ground_geoms)
                self._toe_gap[k] = [min(mujoco.mj_geomDistance(m, data, toe, g, GAP_MAX, None) for g in rob.ground_geoms)
                                    for toe in rob.toe_geoms]
        if body_at is not None:
            self._body_low = (body_at[..., 2] - terrain.height(body_at[..., 0], body_at[..., 1])).min(axis=1)
            self._toe_gap = terrain.sphere_clearance(self._toes, rob.params.leg.toe_radius)

    def toe_positions(self) -> np.ndarray:
        """(n, n_legs, 3) world position of each toe sphere's centre, m."""
        if self._toes is None:
            self._kinematics()
        return self._toes

    def body_clearance(self) -> np.ndarray:
        """(n,) clearance of the body box above the ground (its lowest corner's height on the flat floor), m
        (<= 0: the body hits the ground)."""
        if self._toes is None:
            self._kinematics()
        return self._body_low

    def toe_clearance(self) -> np.ndarray:
        """(n, n_legs) clearance of each toe sphere above the ground (its lowest point's height on the flat
        floor), m (<= 0 in contact)."""
        if self._toes is None:
            self._kinematics()
        return self._toe_gap

    def contact(self) -> np.ndarray:
        """(n, n_legs) bool: the toe touches the floor (true contact, for analysis only)."""
        return self.toe_clearance() <= 0.0

    def encoder_readings(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, 6) hip angle and speed as the controller read them (the same quantisation, replayed)."""
        rob = self.robot
        encoders = Encoders(rob.params, self.period)
        angle, speed = np.empty((self.n, 6)), np.empty((self.n, 6))
        index = rob.motor_hip_qpos
        for k in range(self.n):
            angle[k], speed[k] = encoders.read(self.qpos[k], index)
        return angle, speed

    def body_pose(self) -> dict[str, np.ndarray]:
        """Body position (m), attitude (rad) and velocity (m/s, rad/s) columns."""
        q, v, n = self.qpos[: self.n], self.qvel[: self.n], self.n
        if self.robot.kind.planar:
            return {"x_m": q[:, 0], "z_m": q[:, 1], "pitch_rad": q[:, 2],
                    "vx_mps": v[:, 0], "vz_mps": v[:, 1], "pitch_rate_radps": v[:, 2]}
        euler = Rotation.from_quat(q[:, 3:7], scalar_first=True).as_euler("ZYX") if n else np.zeros((0, 3))
        return {"x_m": q[:, 0], "y_m": q[:, 1], "z_m": q[:, 2],
                "roll_rad": euler[:, 2], "pitch_rad": euler[:, 1], "yaw_rad": euler[:, 0],
                "vx_mps": v[:, 0], "vy_mps": v[:, 1], "vz_mps": v[:, 2],
                "roll_rate_radps": v[:, 3], "pitch_rate_radps": v[:, 4], "yaw_rate_radps": v[:, 5]}

    def body_coordinates(self) -> np.ndarray:
        """(n, d) the body's coordinates of :mod:`rhex.simulation.kicks` (height above the ground, forward speed,
        pitch, pitch rate; in 3D also lateral speed, roll and the roll and yaw rates), SI."""
        from rhex.simulation.kicks import body_coordinates

        return body_coordinates(self.robot, self.qpos[: self.n], self.qvel[: self.n])

    def columns(self) -> dict[str, np.ndarray]:
        """Every logged quantity as a named column of length n."""
        n, rob = self.n, self.robot
        cols: dict[str, np.ndarray] = {"time_s": self.time}
        cols.update(self.body_pose())
        m2j = rob.motor_to_joint
        hip_angle, hip_speed = self.leg_hip_angle, self.leg_hip_speed
        enc_angle, enc_speed = self.encoder_readings()
        clearance = self.toe_clearance()
        for i in range(6):
            leg = f"leg{i + 1}"
            cols[f"{leg}_angle_rad"] = hip_angle[:, m2j[i]]
            cols[f"{leg}_speed_radps"] = hip_speed[:, m2j[i]]
            cols[f"{leg}_duty"] = self.duty[:, i]
            cols[f"{leg}_current_a"] = self.motor_current[:, i]
            cols[f"{leg}_torque_nm"] = self.hip_torque[:, i]
            cols[f"{leg}_encoder_angle_rad"] = enc_angle[:, i]
            cols[f"{leg}_encoder_speed_radps"] = enc_speed[:, i]
            cols[f"{leg}_state"] = self.leg_state[:n, i]
        for j, name in enumerate(rob.leg_names):
            cols[f"{name}_compression_m"] = self.spring_compression[:, j]
            cols[f"{name}_toe_clearance_m"] = clearance[:, j]
            cols[f"{name}_contact"] = (clearance[:, j] <= 0.0).astype(np.int64)
        cols["bus_voltage_v"] = self.bus_voltage
        cols["battery_current_a"] = self.battery_current
        cols["power_w"] = self.power
        cols["measured_bus_voltage_v"] = self.measured_bus_voltage
        for i, term in enumerate(ENERGY_TERMS):
            cols[f"{term}_energy_j"] = self.energy[:n, i]
        for i, axis in enumerate("xyz"):
            cols[f"gyro_{axis}_radps"] = self.imu[:n, i]
        for i, axis in enumerate("xyz"):
            cols[f"accelerometer_{axis}_mps2"] = self.imu[:n, 3 + i]
        return cols


class BatchLog:
    """The logs of R robots run in lockstep: preallocated blocks with a robot axis, row k of every robot
    written at once (by the runner's compiled steps); :meth:`log` copies robot i's out as its own
    :class:`RunLog`, so that the blocks can go."""

    def __init__(self, robot: RobotModel, n_steps: int, robots: int, period: float):
        m = robot.model
        self.qpos = np.zeros((n_steps, robots, m.nq))
        self.qvel = np.zeros((n_steps, robots, m.nv))
        self.motor = np.zeros((n_steps, robots, 3, 6))
        self.scalars = np.zeros((n_steps, robots, 5))
        self.energy = np.zeros((n_steps, robots, len(ENERGY_TERMS)))
        self.leg_state = np.zeros((n_steps, robots, 6), dtype=np.int64)
        self.imu = np.zeros((n_steps, robots, 6))
        self.robot, self.period = robot, period

    def log(self, i: int, n: int, failure: RunStopped | None) -> RunLog:
        """Robot i's log of ``n`` rows, ended by ``failure`` (None: complete)."""
        rows = [np.ascontiguousarray(block[:n, i]) for block in
                (self.qpos, self.qvel, self.motor, self.scalars, self.energy, self.leg_state, self.imu)]
        log = RunLog(self.robot, self.period, *rows)
        log.finish(n, failure)
        return log
