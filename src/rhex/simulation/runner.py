"""The fixed-rate simulation loop: sense, control, actuate, step MuJoCo, log.

Each control period (1 ms at the thesis's 1 kHz, §4.4):

1. the robot computer reads its encoders, bus voltage and (when fitted) gyro at t (rhex.sensing);
2. the controller turns those readings into six duties (rhex.control);
3. the plant holds the duties over the period and, at every physics substep, turns them
   into hip torques from the state MuJoCo has, drawing on the battery (rhex.actuation);
4. MuJoCo integrates the rigid body, legs and contacts over each substep;
5. the state at t, the plant's outputs over the period and the readings are logged.

The run stops, keeping its partial log marked incomplete, when the state
stops being physical: a NaN, the body centre through the floor, or mechanical
energy rising by more than the battery has delivered (plus 1 J and 1 % slack),
which only numerical blow-up can do, since the motors are the only source.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from rhex.actuation import Actuators
from rhex.control.interface import Controller, Sensors
from rhex.errors import InputError, Interrupted, RunInterrupted, SimulationDiverged
from rhex.model import RobotModel, build_model
from rhex.params import RobotParams
from rhex.sensing.gyro import GyroSpec
from rhex.sensing.gyro_stream import StreamingGyro
from rhex.sensing.onboard import BusVoltmeter, Encoders
from rhex.simulation.log import RunLog


@dataclass(frozen=True)
class InitialState:
    """Where a run starts: legs at ``hip_angles`` (rad, per model leg), body centre at ``height`` m
    (None: resting on its springs), pitch (rad, about +y, nose down), velocities (m/s, rad/s)."""

    hip_angles: tuple[float, ...] | float = 0.0
    height: float | None = None
    pitch: float = 0.0
    forward_speed: float = 0.0
    vertical_speed: float = 0.0
    pitch_rate: float = 0.0


class BodyState:
    """A model-independent view of the body's state in a run, for stop conditions: reads the live
    ``MjData`` through the model kind's addresses (:class:`rhex.model.ModelKind`)."""

    def __init__(self, robot: RobotModel, data: mujoco.MjData):
        self._kind, self._data = robot.kind, data
        self._toes, self._toe_radius = robot.toe_geoms, robot.params.leg.toe_radius

    @property
    def toe_clearance(self) -> np.ndarray:
        """(n_legs,) each toe's lowest point above the floor, m (<= 0: in contact)."""
        return self._data.geom_xpos[self._toes, 2] - self._toe_radius

    @property
    def x(self) -> float:
        """Body centre's forward position, m."""
        return float(self._data.qpos[self._kind.x_qpos])

    @property
    def z(self) -> float:
        """Body centre's height, m."""
        return float(self._data.qpos[self._kind.z_qpos])

    @property
    def forward_speed(self) -> float:
        """Body centre's forward speed, m/s."""
        return float(self._data.qvel[self._kind.forward_dof])

    @property
    def vertical_speed(self) -> float:
        """Body centre's vertical speed, m/s (positive up)."""
        return float(self._data.qvel[self._kind.vertical_dof])


StopCondition = Callable[[BodyState, float], bool]

# MuJoCo writes its warnings (e.g. an unstable step) to MUJOCO_LOG.TXT in the working directory; the
# runner keeps the latest in memory instead and names it when it reports a divergence.
MUJOCO_WARNINGS: deque[str] = deque(maxlen=16)
mujoco.set_mju_user_warning(MUJOCO_WARNINGS.append)


class Simulation:
    """One robot in one scene, run by a controller at the control rate."""

    def __init__(self, params: RobotParams, kind: str = "sagittal", *, seed: int = 0, gyro: GyroSpec | None = None):
        """``gyro``: fit this gyro (a Table 4 preset); the controller then gets its readings in
        ``Sensors.gyro`` (rad/s, body axes) through :class:`rhex.sensing.gyro_stream.StreamingGyro`."""
        self.params = params
        self.seed = seed
        self.gyro = gyro
        self.robot: RobotModel = build_model(params, kind)
        self.model = self.robot.model
        self.data = mujoco.MjData(self.model)
        self.control_period = 1.0 / params.sim.control_rate
        self.substeps = round(self.control_period / params.sim.timestep)

    def run(self, controller: Controller, duration: float, *, initial: InitialState = InitialState(),
            stop: StopCondition | None = None, progress: Callable[[float], None] | None = None) -> RunLog:
        """Run for ``duration`` s (or until ``stop(state, t)`` is true, ``state`` a :class:`BodyState`) and
        return the log.

        A divergence does not raise: the log comes back with ``complete = False``
        and the cause in ``log.failure``. Ctrl-C raises :class:`rhex.errors.RunInterrupted` carrying
        the log so far, likewise marked incomplete.
        """
        rob, m, d = self.robot, self.model, self.data
        rob.set_standing(d, hip_angles=np.asarray(initial.hip_angles, dtype=float), height=initial.height,
                         pitch=initial.pitch, velocity=(initial.forward_speed, initial.vertical_speed),
                         pitch_rate=initial.pitch_rate)
        rng = np.random.default_rng(self.seed)
        plant = Actuators(self.params, self.control_period, rob.motor_to_joint, self.substeps)
        encoders = Encoders(self.params, self.control_period)
        n_steps = int(round(duration / self.control_period))
        if n_steps < 1:
            raise InputError(f"duration = {duration} s is shorter than one control period ({self.control_period} s)")
        voltmeter = BusVoltmeter(self.params, rng, n_steps)
        gyro = None if self.gyro is None else StreamingGyro(self.gyro, self.control_period, rng)
        imu = rob.imu_adr
        log = RunLog.allocate(rob, n_steps, self.control_period)

        hip_q = rob.motor_hip_qpos
        hip_v = rob.hip_dof                        # each model leg's hip speed in qvel
        z_adr = rob.height_qpos
        sensors = Sensors()
        state = BodyState(rob, d)
        duty = np.zeros(6)
        energy0 = float(d.energy[0] + d.energy[1])
        report_every = max(1, n_steps // 100)
        failure = None
        MUJOCO_WARNINGS.clear()
        done = 0
        period, substeps = self.control_period, self.substeps
        # MjData's arrays are fixed buffers: take their views once, outside the 1 kHz loop.
        qpos, qvel, ctrl, sensordata, energy_now = d.qpos, d.qvel, d.ctrl, d.sensordata, d.energy
        bias = m.actuator_biasprm
        rate_dof, rate_axis = rob.body_rate_dofs
        true_rate = np.zeros(3)
        try:
            for k in range(n_steps):
                t = k * period
                sensors.time = t
                sensors.leg_angle, sensors.leg_speed = encoders.read(qpos, hip_q)
                sensors.bus_voltage = voltmeter.read(plant.bus_voltage, k)
                sensors.duty = duty
                if gyro is not None:
                    true_rate[rate_axis] = qvel[rate_dof]      # the body's rate at t, in body axes
                    sensors.gyro = gyro.read(true_rate)
                if k == 0:
                    controller.reset(sensors)
                duty = controller.step(sensors)
                log.record_state(k, t, d, sensors.bus_voltage, controller.leg_state)
                plant.command(duty)
                plant.drive(qvel, hip_v, ctrl, bias)
                mujoco.mj_step(m, d)
                log.imu[k] = sensordata[imu:imu + 6]   # the first substep's forward pass computed them at t
                for _ in range(substeps - 1):
                    plant.settle_and_drive(qvel, hip_v, ctrl, bias)
                    mujoco.mj_step(m, d)
                plant.settle(qvel, hip_v)
                log.record_plant(k, plant)
                done = k + 1
                delivered = plant.energy[0]
                energy = energy_now[0] + energy_now[1]
                if not (qpos[z_adr] > 0.0 and energy - energy0 < delivered + 1.0 + 0.01 * abs(energy0)):
                    failure = _diagnose(d, z_adr, energy - energy0, delivered, t + period)
                    break
                if stop is not None and stop(state, t + period):
                    break
                if progress is not None and k % report_every == 0:
                    progress(t)
        except KeyboardInterrupt:
            log.finish(done, Interrupted(done * period))
            raise RunInterrupted(log) from None
        log.finish(done, failure)
        return log


def _diagnose(d: mujoco.MjData, z_adr: int, gained: float, delivered: float, t: float) -> SimulationDiverged:
    """The cause of a divergence, with MuJoCo's last warning of this run if it gave one."""
    failure = _cause(d, z_adr, gained, delivered, t)
    if MUJOCO_WARNINGS:
        return SimulationDiverged(t, f"{failure.cause} (MuJoCo: {MUJOCO_WARNINGS[-1].strip()})")
    return failure


def _cause(d: mujoco.MjData, z_adr: int, gained: float, delivered: float, t: float) -> SimulationDiverged:
    if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
        return SimulationDiverged(t, "the state became NaN or infinite")
    if not d.qpos[z_adr] > 0.0:
        return SimulationDiverged(t, f"the body centre went through the floor (z = {d.qpos[z_adr]:.4f} m)")
    return SimulationDiverged(t, f"energy blow-up: mechanical energy rose {gained:.2f} J, "
                                 f"but the battery delivered only {delivered:.2f} J")
