"""The fixed-rate simulation loop: sense, control, actuate, step MuJoCo, log; one robot or a batch.

Each control period (1 ms at the thesis's 1 kHz, §4.4):

1. the robot computer reads its encoders, bus voltage and (when fitted) gyro at t (rhex.sensing);
2. the controller turns those readings into six duties (rhex.control);
3. the plant holds the duties over the period and, at every physics substep, turns them
   into hip torques from the state MuJoCo has, drawing on the battery (rhex.actuation);
4. MuJoCo integrates the rigid body, legs and contacts over each substep;
5. the state at t, the plant's outputs over the period and the readings are logged.

A batch runs R robots of one model in lockstep (:func:`run_batch`): every step above is one
vectorised call over the robot axis, and MuJoCo steps the robots on its own thread pool
(:class:`mujoco.batch.Batch`, bit-identical to one ``MjData`` per robot at any thread count). Each
robot has its own seed, initial state, stop condition, duration and controller settings; a robot
that finishes, stops or fails drops out of the physics. One robot (:class:`Simulation`) is the
batch of one, stepping its own ``MjData``. :class:`Stepper` runs the same periods for a caller that steps
its robots one period at a time, each on its own clock (the Gymnasium environments, :mod:`rhex.envs`).

A robot's run stops, keeping its partial log marked incomplete, when its state
stops being physical: a NaN, the body centre through the floor (below the
terrain's lowest ground), or mechanical energy rising by more than the battery
has delivered (plus what pushes can have added, 1 J and 1 % slack), which only
numerical blow-up can do, since the motors and the pushes are the only sources.
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from rhex.actuation import Actuators
from rhex.actuation.plant import settle_robots
from rhex.control.interface import Controller, PerRobot, Sensors
from rhex.errors import InputError, Interrupted, RunInterrupted, RunStopped, SimulationDiverged
from rhex.model import RobotModel, build_model
from rhex.params import RobotParams
from rhex.sensing.accelerometer import AccelerometerSpec, accelerometer_preset
from rhex.sensing.accelerometer_stream import StreamingAccelerometers, accelerometer_generator
from rhex.sensing.gyro import GyroSpec, gyro_preset
from rhex.sensing.gyro_stream import StreamingGyros, gyro_generator
from rhex.sensing.onboard import BusVoltmeter, Encoders, adc_reading, quantise_encoders
from rhex.simulation.log import BatchLog, RunLog
from rhex.simulation.kicks import Kick, check_kick, kick_body
from rhex.simulation.pushes import Push, push_schedule, push_work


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
    """A model-independent view of one robot's body state in a run, for stop conditions: reads its live
    state (``qpos``, ``qvel``, ``geom_xpos``) through the model kind's addresses (:class:`rhex.model.ModelKind`)."""

    def __init__(self, robot: RobotModel, qpos: np.ndarray, qvel: np.ndarray, geom_xpos: np.ndarray):
        self._kind, self._qpos, self._qvel, self._geom_xpos = robot.kind, qpos, qvel, geom_xpos
        self._toes, self._toe_radius, self._terrain = robot.toe_geoms, robot.params.leg.toe_radius, robot.terrain

    @property
    def toe_clearance(self) -> np.ndarray:
        """(n_legs,) each toe's gap to the ground, m (<= 0: in contact): its lowest point's height on flat ground,
        its distance to the height field on rough ground, its lowest point above the ground beneath it on a slope
        or a step (:mod:`rhex.model.terrain`)."""
        toes = self._geom_xpos[self._toes]
        if self._terrain.flat:
            return toes[:, 2] - self._toe_radius
        if self._terrain.kind == "rough":
            return self._terrain.sphere_clearance(toes, self._toe_radius)
        return toes[:, 2] - self._toe_radius - self._terrain.height(toes[:, 0], toes[:, 1])

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the robot's ``qpos`` and ``qvel`` now."""
        return self._qpos.copy(), self._qvel.copy()

    @property
    def x(self) -> float:
        """Body centre's forward position, m."""
        return float(self._qpos[self._kind.x_qpos])

    @property
    def z(self) -> float:
        """Body centre's height, m."""
        return float(self._qpos[self._kind.z_qpos])

    @property
    def forward_speed(self) -> float:
        """Body centre's forward speed, m/s."""
        return float(self._qvel[self._kind.forward_dof])

    @property
    def vertical_speed(self) -> float:
        """Body centre's vertical speed, m/s (positive up)."""
        return float(self._qvel[self._kind.vertical_dof])


StopCondition = Callable[[BodyState, float], bool]
BATCH = 32     # robots an experiment simulates at once (their logs are kept until it has analysed them)

# MuJoCo writes its warnings (e.g. an unstable step) to MUJOCO_LOG.TXT in the working directory and the
# terminal; the runner reads each robot's from its own warning counters instead (_warning_text) and names
# them when it reports a divergence.
mujoco.set_mju_user_warning(lambda message: None)


@dataclass(frozen=True)
class Run:
    """One robot's run in a batch: its controller (of one robot), how long (s), from where, when to stop
    (``stop(state, t)``, ``state`` a :class:`BodyState`), its seed (sensor noise), gyro (a Table 4
    preset: the controller then gets its readings in ``Sensors.gyro``), accelerometer (a preset of
    :mod:`rhex.sensing.accelerometer`: its readings in ``Sensors.accelerometer``), pushes on its body
    (:mod:`rhex.simulation.pushes`) and a kick to its state (:mod:`rhex.simulation.kicks`)."""

    controller: Controller
    duration: float
    initial: InitialState = InitialState()
    stop: StopCondition | None = None
    seed: int = 0
    gyro: GyroSpec | None = None
    pushes: tuple[Push, ...] = ()
    kick: Kick | None = None
    accelerometer: AccelerometerSpec | None = None


def fitted_sensors(controller: Controller) -> dict[str, GyroSpec | AccelerometerSpec | None]:
    """The optional sensors a controller reads (:meth:`rhex.control.Controller.reads`: each a preset's name), as
    :class:`Run`'s and :class:`Simulation`'s keyword arguments; None for a sensor it does not read."""
    reads = controller.reads()
    return {"gyro": gyro_preset(reads["gyro"]) if "gyro" in reads else None,
            "accelerometer": accelerometer_preset(reads["accelerometer"]) if "accelerometer" in reads else None}


class Simulation:
    """One robot in one scene, run by a controller at the control rate: the batch of one."""

    def __init__(self, params: RobotParams, kind: str = "sagittal", *, seed: int = 0, gyro: GyroSpec | None = None,
                 accelerometer: AccelerometerSpec | None = None):
        """``gyro``: fit this gyro (a Table 4 preset); the controller then gets its readings in
        ``Sensors.gyro`` (rad/s, body axes) through :class:`rhex.sensing.gyro_stream.StreamingGyros`;
        ``accelerometer`` likewise, in ``Sensors.accelerometer``
        (:class:`rhex.sensing.accelerometer_stream.StreamingAccelerometers`)."""
        self.params = params
        self.seed = seed
        self.gyro, self.accelerometer = gyro, accelerometer
        self.robot: RobotModel = build_model(params, kind)
        self.model = self.robot.model
        self.data = mujoco.MjData(self.model)

    def run(self, controller: Controller, duration: float, *, initial: InitialState = InitialState(),
            stop: StopCondition | None = None, progress: Callable[[float], None] | None = None,
            pushes: tuple[Push, ...] = ()) -> RunLog:
        """Run for ``duration`` s (or until ``stop(state, t)`` is true, ``state`` a :class:`BodyState`) and
        return the log.

        A divergence does not raise: the log comes back with ``complete = False``
        and the cause in ``log.failure``. Ctrl-C raises :class:`rhex.errors.RunInterrupted` carrying
        the log so far, likewise marked incomplete.
        """
        run = Run(controller, duration, initial, stop, self.seed, self.gyro, pushes, accelerometer=self.accelerometer)
        report = None if progress is None else (lambda done: progress(done * duration))
        return _Fleet(self.robot, [run], data=self.data).run(report)[0]


def run_batch(params: RobotParams, kind: str, runs: Sequence[Run], *, workers: int = 1,
              progress: Callable[[float], None] | None = None) -> list[RunLog]:
    """Run every robot of ``runs`` (one model: ``params``, ``kind``) in lockstep and return their logs, in order:
    to the bit those of the runs one at a time (:class:`Simulation`), for any ``workers`` (MuJoCo's threads).
    ``progress(done)`` is called with the fraction of the robots' steps done (a robot that ended early counts
    whole). Ctrl-C raises KeyboardInterrupt (for one robot, :class:`rhex.errors.RunInterrupted` with its log)."""
    if not runs:
        return []
    return _Fleet(build_model(params, kind), list(runs), workers=workers).run(progress)


def run_groups(groups: Sequence[tuple[RobotParams, str, Sequence[Run]]], *, workers: int = 1,
               progress: Callable[[float], None] | None = None) -> list[list[RunLog]]:
    """Batches of different models (each group: its parameters, model kind and runs, one :func:`run_batch`) on
    up to ``workers`` threads at once, since MuJoCo and the compiled steps release the GIL; each group's logs, to
    the bit those of the groups one at a time. The threads are daemons: Ctrl-C stops the command at once.
    ``progress(done)``: the fraction done (on threads, the first group's, from its thread alone)."""
    if workers <= 1 or len(groups) <= 1:
        n = len(groups)
        return [run_batch(params, kind, runs, workers=workers,
                          progress=None if progress is None else (lambda done, i=i: progress((i + done) / n)))
                for i, (params, kind, runs) in enumerate(groups)]
    results: list = [None] * len(groups)
    todo = queue.SimpleQueue()
    for i in range(len(groups)):
        todo.put(i)
    threads_each = max(1, workers // len(groups))

    def work() -> None:
        while True:
            try:
                i = todo.get_nowait()
            except queue.Empty:
                return
            params, kind, runs = groups[i]
            try:
                results[i] = run_batch(params, kind, runs, workers=threads_each,
                                       progress=progress if i == 0 else None)
            except BaseException as error:          # re-raised by the caller's thread
                results[i] = error

    threads = [threading.Thread(target=work, daemon=True) for _ in range(min(workers, len(groups)))]
    for thread in threads:
        thread.start()
    for thread in threads:
        while thread.is_alive():
            thread.join(0.1)                        # a short wait: Ctrl-C reaches the caller between waits
    for result in results:
        if isinstance(result, BaseException):
            raise result
    return results


class _Physics:
    """The MuJoCo state of R robots of one model, as (R, ...) arrays: one ``MjData`` (R = 1), or MuJoCo's
    batch on ``workers`` threads. ``step(ids)`` advances the robots numbered ``ids`` (None: all) one substep;
    ``failed`` collects the robots MuJoCo raised an error in, with its message."""

    def __init__(self, robot: RobotModel, starts: list[InitialState], data: mujoco.MjData | None, workers: int):
        model = self.model = robot.model
        self.batch = None
        self.failed: list[tuple[int, str]] = []
        d = data if data is not None else mujoco.MjData(model)
        if len(starts) == 1:
            _start(robot, d, starts[0])
            self.data = d

            def step(ids: np.ndarray | None) -> None:
                try:
                    mujoco.mj_step(model, d)
                except mujoco.FatalError as error:
                    self.failed.append((0, str(error)))

            self.step = step
            self.qpos, self.qvel, self.ctrl = d.qpos[None], d.qvel[None], d.ctrl[None]
            self.energy, self.sensordata, self.geom_xpos = d.energy[None], d.sensordata[None], d.geom_xpos[None]
            self.bias, self.xfrc = model.actuator_biasprm[None], d.xfrc_applied[None]
            return
        from mujoco.batch import Batch

        b = self.batch = Batch(model, len(starts), nthread=max(1, min(workers, len(starts))))
        for row, start in zip(b.state, starts):
            _start(robot, d, start)
            mujoco.mj_getState(model, d, row, mujoco.mjtState.mjSTATE_INTEGRATION)
        self.qpos, self.qvel, self.ctrl = b.qpos, b.qvel, b.ctrl
        self.energy, self.sensordata, self.geom_xpos = b.bind("energy"), b.bind("sensordata"), b.bind("geom_xpos")
        self.bias, self.xfrc = b.expand("actuator_biasprm"), b.xfrc_applied
        b.forward()          # the derived fields (energy, sensors, kinematics) at the start, as each MjData has them
        self.step = self._step_batch

    def _step_batch(self, ids: np.ndarray | None) -> None:
        from mujoco.batch import SimulationError

        try:
            self.batch.step(ids)
        except SimulationError as error:
            self.failed.extend((int(i), self.batch.error(int(i))) for i in error.ids)

    def forward(self, i: int) -> None:
        """Robot ``i``'s derived fields (kinematics, energy, sensors) from its state now (MuJoCo's forward pass)."""
        if self.batch is None:
            mujoco.mj_forward(self.model, self.data)
        else:
            self.batch.forward(np.array([i], dtype=np.int32))

    def warning(self, i: int) -> str | None:
        """MuJoCo's warnings in robot ``i``'s run, as its text, or None."""
        if self.batch is None:
            stats = np.array([(w.lastinfo, w.number) for w in self.data.warning])
        else:
            stats = self.batch.warning[i]
        raised = [mujoco.mju_warningText(kind, int(stats[kind, 0])) for kind in np.flatnonzero(stats[:, 1])]
        return "; ".join(text.strip() for text in raised) or None


class _Fleet:
    """R robots of one model, their plant, sensors, stacked controller and logs, stepped in lockstep."""

    def __init__(self, robot: RobotModel, runs: list[Run], *, data: mujoco.MjData | None = None, workers: int = 1):
        params = robot.params
        self.robot, self.runs, self.params = robot, runs, params
        self.period = 1.0 / params.sim.control_rate
        self.substeps = round(self.period / params.sim.timestep)
        self.n_steps = []
        for run in runs:
            n = int(round(run.duration / self.period))
            if n < 1:
                raise InputError(f"duration = {run.duration} s is shorter than one control period ({self.period} s)")
            self.n_steps.append(n)
        for sensor, article in (("gyro", "a"), ("accelerometer", "an")):
            if len({getattr(run, sensor) is None for run in runs}) > 1:
                raise ValueError(f"a batch's robots either all carry {article} {sensor} or none does")
        for i, run in enumerate(runs):
            for sensor, preset in run.controller.reads().items():
                fitted = getattr(run, sensor)
                if fitted is None or fitted.slug != preset:
                    raise InputError(f"the {run.controller.name} controller reads the {preset} {sensor}, which run {i} "
                                     f"does not fit ({'none' if fitted is None else fitted.slug}); allowed: the run "
                                     "fitted with **fitted_sensors(controller)")
        self.pushes: dict[int, list[tuple[int, np.ndarray, float]]] = {}     # period -> (robot, force N, work bound J)
        for i, (run, n) in enumerate(zip(runs, self.n_steps)):
            schedule = push_schedule(run.pushes, robot.kind.name, robot.kind.planar, run.duration, run.seed,
                                     self.period)
            for k in sorted(schedule):
                if k < n:
                    self.pushes.setdefault(k, []).extend((i, force, impulse) for force, impulse in schedule[k])
        self.kicks: dict[int, list[tuple[int, Kick]]] = {}     # period -> (robot, its kick)
        for i, (run, n) in enumerate(zip(runs, self.n_steps)):
            if run.kick is not None:
                check_kick(robot, run.controller, run.kick)
                k = math.floor(run.kick.time / self.period + 1e-9)
                if k < n:
                    self.kicks.setdefault(k, []).append((i, run.kick))
        self.physics = _Physics(robot, [run.initial for run in runs], data, workers)
        self.energy0 = self.physics.energy[:, 0] + self.physics.energy[:, 1]
        self.controller = _stacked([run.controller for run in runs])

    def run(self, progress: Callable[[float], None] | None) -> list[RunLog]:
        rob, params, runs, ph = self.robot, self.params, self.runs, self.physics
        n_robots, period, substeps = len(runs), self.period, self.substeps
        rngs = [np.random.default_rng(run.seed) for run in runs]
        plant = Actuators(params, period, rob.motor_to_joint, substeps, robots=n_robots)
        encoders = Encoders(params, period, robots=n_robots)
        voltmeter = BusVoltmeter(params, rngs, self.n_steps)
        gyros = None if runs[0].gyro is None else StreamingGyros([run.gyro for run in runs], period)
        for i, run in enumerate(runs if gyros is not None else ()):
            gyros.power_up(i, gyro_generator(run.seed))
        accels = (None if runs[0].accelerometer is None else
                  StreamingAccelerometers([run.accelerometer for run in runs], period))
        for i, run in enumerate(runs if accels is not None else ()):
            accels.power_up(i, accelerometer_generator(run.seed))
        n_max = max(self.n_steps)
        log = BatchLog(rob, n_max, n_robots, period)
        controller = self.controller
        imu = rob.imu_adr
        hip_q, hip_v = rob.motor_hip_qpos, rob.hip_dof
        rate_dof, rate_axis = rob.body_rate_dofs
        qpos, qvel, ctrl, bias = ph.qpos, ph.qvel, ph.ctrl, ph.bias
        sensors = Sensors(leg_angle=encoders.angle, leg_speed=encoders.speed, bus_voltage=np.zeros(n_robots),
                          duty=np.zeros((n_robots, 6)), gyro=None if gyros is None else np.zeros((n_robots, 3)),
                          accelerometer=None if accels is None else np.zeros((n_robots, 3)))
        true_rate = np.zeros((n_robots, 3))
        stops = [(i, run.stop, BodyState(rob, qpos[i], qvel[i], ph.geom_xpos[i]))
                 for i, run in enumerate(runs) if run.stop is not None]
        # per robot: still running, steps done, the last step; and the checks' constants (z address, energy at t = 0)
        running = np.ones(n_robots, dtype=np.bool_)
        done = np.zeros(n_robots, dtype=np.int64)
        ends = np.asarray(self.n_steps, dtype=np.int64)
        ended = np.zeros(n_robots, dtype=np.bool_)
        unsound = np.zeros(n_robots, dtype=np.bool_)
        failures: list[RunStopped | None] = [None] * n_robots
        active, ids = plant.all, None              # the robots running; MuJoCo's to step (None: all)
        read = (encoders.counts_per_rad, encoders.rate, voltmeter.noise, voltmeter.step_v)
        report_every, total_steps = max(1, n_max // 100), float(sum(self.n_steps))
        wired = plant.wired(qvel, hip_v, ctrl, bias)
        step, leg_state, measured = ph.step, controller.leg_state, sensors.bus_voltage
        imu_now = ph.sensordata[:, imu:imu + 6]
        force_now = ph.sensordata[:, imu + 3:imu + 6]   # the newest forward pass's: one substep before t (at k 0, t)
        log_rows = (log.qpos, log.qvel, log.scalars)
        pushed_work = np.zeros(n_robots)         # J, what pushes may have added to the mechanical energy
        checks = (ph.energy, self.energy0, pushed_work, rob.height_qpos, rob.terrain.lowest, leg_state, ends, done,
                  unsound, ended, log.motor, log.scalars, log.energy, log.leg_state)
        pushing, push_at, kick_at, failed = False, self.pushes, self.kicks, ph.failed
        # the compiled steps' arrays after (k, t) and (k, active): the same every period
        reading = (qpos, qvel, hip_q, *read, plant.bus, encoders.angle, encoders.speed, measured, *log_rows)
        ending = (wired.constants, *wired.settle_args, qpos, *checks)
        try:
            for k in range(n_max):
                t = k * period
                sensors.time = t
                if kick_at and k in kick_at:
                    self._kick(k, controller, pushed_work)
                _read_sensors(k, t, *reading)
                if gyros is not None:
                    true_rate[:, rate_axis] = qvel[:, rate_dof]      # the bodies' rates at t, in body axes
                    sensors.gyro[:] = gyros.read(true_rate)
                if accels is not None:
                    sensors.accelerometer[:] = accels.read(force_now)
                if k == 0:
                    controller.reset(sensors)
                duty = controller.step(sensors)
                wired.begin(duty, active, sensors.duty)
                if push_at and (pushing or k in push_at):
                    pushing = self._push(k, pushed_work)
                step(ids)
                log.imu[k] = imu_now          # the first substep's forward pass computed them at t
                for _ in range(substeps - 1):
                    wired.between(active)
                    step(ids)
                n_ended = _end_period(k, active, *ending)
                if stops or n_ended or failed:
                    n_ended += self._ends(k, running, plant, failures, stops, unsound, ended)
                if n_ended:
                    controller.finish(np.flatnonzero(running & ended))
                    running &= ~ended
                    active = np.flatnonzero(running)
                    if active.size == 0:
                        break
                    ids = active.astype(np.int32)
                if progress is not None and k % report_every == 0:
                    progress(float(np.where(running, done, ends).sum()) / total_steps)
        except KeyboardInterrupt:
            for i in np.flatnonzero(running & ~ended):
                failures[i] = Interrupted(done[i] * period)
            logs = self._finish(log, done, failures)
            if n_robots == 1:
                raise RunInterrupted(logs[0]) from None
            raise
        return self._finish(log, done, failures)

    def _push(self, k: int, pushed_work: np.ndarray) -> bool:
        """Period k's pushes on the bodies (the last period's lifted); whether any acts."""
        xfrc, body, kind = self.physics.xfrc, self.robot.body_id, self.robot.kind
        xfrc[:, body, :3] = 0.0
        for i, force, impulse in self.pushes.get(k, ()):
            xfrc[i, body, :3] += force
            speed = float(np.hypot(self.physics.qvel[i, kind.forward_dof], self.physics.qvel[i, kind.vertical_dof]))
            pushed_work[i] += push_work(impulse, speed, self.params.body.mass)
        return k in self.pushes

    def _kick(self, k: int, controller: Controller, pushed_work: np.ndarray) -> None:
        """Period k's kicks, before the robots' readings; what a kick adds to a body's mechanical energy joins what
        pushes may have added."""
        ph = self.physics
        for i, kick in self.kicks[k]:
            ph.forward(i)
            before = ph.energy[i, 0] + ph.energy[i, 1]
            kick_body(self.robot, ph.qpos[i], ph.qvel[i], kick.body)
            ph.forward(i)
            pushed_work[i] += max(0.0, float(ph.energy[i, 0] + ph.energy[i, 1] - before))
            controller.kick(i, kick.controller)

    def _ends(self, k: int, running: np.ndarray, plant: Actuators, failures: list, stops: list,
              unsound: np.ndarray, ended: np.ndarray) -> int:
        """After period k: each unsound robot's failure, MuJoCo's errors, the stop conditions of the robots that
        ran it; returns how many robots these end besides those ``ended`` already marks (unsound ones and those
        at their duration)."""
        t, count = k * self.period + self.period, 0
        for i in np.flatnonzero(unsound):
            failures[i] = self._diagnose(int(i), t, float(plant.batch_energy[i, 0]))
            unsound[i] = False
        for i, message in self.physics.failed:
            if running[i] and failures[i] is None:
                failures[i] = SimulationDiverged(t, f"MuJoCo: {message.strip()}")
                count += not ended[i]
                ended[i] = True
        self.physics.failed.clear()
        for i, stop, state in stops:
            if running[i] and failures[i] is None and stop(state, t) and not ended[i]:
                ended[i] = True
                count += 1
        return count

    def _diagnose(self, i: int, t: float, delivered: float) -> SimulationDiverged:
        """The cause of robot ``i``'s divergence, with MuJoCo's last warning of its run if it gave one."""
        qpos, qvel, z_adr = self.physics.qpos[i], self.physics.qvel[i], self.robot.height_qpos
        gained = float(self.physics.energy[i, 0] + self.physics.energy[i, 1] - self.energy0[i])
        if not (np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
            cause = "the state became NaN or infinite"
        elif not qpos[z_adr] > self.robot.terrain.lowest:
            cause = f"the body centre went through the floor (z = {qpos[z_adr]:.4f} m)"
        else:
            cause = f"energy blow-up: mechanical energy rose {gained:.2f} J, but the battery delivered only {delivered:.2f} J"
        warning = self.physics.warning(i)
        return SimulationDiverged(t, cause if warning is None else f"{cause} (MuJoCo: {warning})")

    def _finish(self, batch_log: BatchLog, done: np.ndarray, failures: list) -> list[RunLog]:
        return [batch_log.log(i, int(n), failure) for i, (n, failure) in enumerate(zip(done, failures))]


class Stepper:
    """R robots of one model that the caller steps one control period at a time (the environments of
    :mod:`rhex.envs`): :func:`run_batch`'s plant, sensors, pushes and checks, but each robot on its own clock
    from its own :meth:`reset`, and the caller choosing, every period, which robots step and what they command.

    A period of the robots ``ids`` is :meth:`sense` (their robot computers' readings at their own times, into
    the rows of ``sensors``) then :meth:`act` (their six duties held over the period through the plant,
    MuJoCo's substeps, the checks of the module docstring). One robot steps its own ``MjData``, more MuJoCo's
    batch, bit-identical to it, so a robot's periods do not depend on the others' or on when they step. A robot
    whose state stops being physical gets its ``failure`` (the runner's :class:`rhex.errors.SimulationDiverged`)
    and must be reset before it steps again.

    The bus voltmeter's noise is drawn from the robot's seed ``horizon`` periods at a time, the first block at
    :meth:`reset`, and the gyro's and the accelerometer's from their own streams of the seed
    (:func:`rhex.sensing.gyro_stream.gyro_generator`,
    :func:`rhex.sensing.accelerometer_stream.accelerometer_generator`), as a run draws them: a robot reset with
    the seed, start and pushes of a :class:`Run`, and driven by the run's controller, goes through the run's
    periods to the bit, whatever the ``horizon`` (tested; a ``@random`` push is timed over ``horizon`` periods,
    so with one the run must be ``horizon`` periods long).
    """

    _diagnose = _Fleet._diagnose             # a robot's divergence named as a batch run names it

    def __init__(self, robot: RobotModel, robots: int = 1, *, gyro: GyroSpec | None = None,
                 accelerometer: AccelerometerSpec | None = None, workers: int = 1, horizon: int = 1000):
        """``gyro``: fit every robot with this gyro (a Table 4 preset; its readings in ``sensors.gyro``, rad/s,
        body axes), ``accelerometer`` with this accelerometer (in ``sensors.accelerometer``, m/s^2); ``workers``:
        MuJoCo's threads for a batch; ``horizon``: periods of noise drawn at a time."""
        if robots < 1 or horizon < 1:
            raise ValueError(f"a stepper needs robots >= 1 and horizon >= 1, got {robots} and {horizon}")
        params = robot.params
        self.robot, self.params, self.gyro, self.horizon = robot, params, gyro, horizon
        self.accelerometer = accelerometer
        self.period = 1.0 / params.sim.control_rate
        self.substeps = round(self.period / params.sim.timestep)
        ph = self.physics = _Physics(robot, [InitialState()] * robots, None, workers)
        self._scratch = None if ph.batch is None else mujoco.MjData(robot.model)     # a reset robot's start
        self.qpos, self.qvel = ph.qpos, ph.qvel
        self.plant = Actuators(params, self.period, robot.motor_to_joint, self.substeps, robots=robots)
        self.encoders = Encoders(params, self.period, robots=robots)
        self.sensors = Sensors(leg_angle=self.encoders.angle, leg_speed=self.encoders.speed,
                               bus_voltage=np.zeros(robots), duty=np.zeros((robots, 6)),
                               gyro=None if gyro is None else np.zeros((robots, 3)),
                               accelerometer=None if accelerometer is None else np.zeros((robots, 3)))
        self.wired = self.plant.wired(ph.qvel, robot.hip_dof, ph.ctrl, ph.bias)
        self.steps = np.zeros(robots, dtype=np.int64)            # periods each robot has run since its reset
        self.failure: list[RunStopped | None] = [None] * robots
        self.energy0 = np.zeros(robots)                          # J, mechanical energy at the reset
        self.pushed_work = np.zeros(robots)                      # J, what pushes may have added since
        self._noise = np.zeros((robots, horizon))
        self._noise_from = np.zeros(robots, dtype=np.int64)      # the period of each robot's noise[:, 0]
        self._rngs: list[np.random.Generator | None] = [None] * robots
        self._gyros = None if gyro is None else StreamingGyros([gyro] * robots, self.period)
        self._true_rate = np.zeros((robots, 3))
        self._accels = (None if accelerometer is None else
                        StreamingAccelerometers([accelerometer] * robots, self.period))
        self._force = ph.sensordata[:, robot.imu_adr + 3:robot.imu_adr + 6]   # as a run reads it (its run())
        self._pushes: list[dict[int, list[tuple[np.ndarray, float]]]] = [{} for _ in range(robots)]
        self._pushing = np.zeros(robots, dtype=np.bool_)
        self._unsound = np.zeros(robots, dtype=np.bool_)
        self._ended = np.zeros(robots, dtype=np.bool_)
        # _end_period's plant and checks, with a one-row log it writes and nobody reads, and no robot at its last step
        self._ending = (self.wired.constants, *self.wired.settle_args, self.qpos, ph.energy, self.energy0,
                        self.pushed_work, robot.height_qpos, robot.terrain.lowest,
                        np.zeros((robots, 6), dtype=np.int64), np.full(robots, np.iinfo(np.int64).max),
                        np.zeros(robots, dtype=np.int64), self._unsound, self._ended, np.zeros((1, robots, 3, 6)),
                        np.zeros((1, robots, 5)), np.zeros((1, robots, 5)), np.zeros((1, robots, 6), dtype=np.int64))
        self._rate_dofs = robot.body_rate_dofs

    @property
    def power(self) -> np.ndarray:
        """(R,) each robot's electrical power from its battery over its last period, W."""
        return self.plant.bus[:, 3]

    @property
    def battery_energy(self) -> np.ndarray:
        """(R,) the energy each robot's battery has delivered since its reset, J."""
        return self.plant.batch_energy[:, 0]

    def time(self, i: int) -> float:
        """Robot ``i``'s time since its reset, s (``k * period``, as a run's)."""
        return float(self.steps[i] * self.period)

    def reset(self, i: int, initial: InitialState = InitialState(), *, seed: int = 0,
              pushes: tuple[Push, ...] = ()) -> None:
        """Start robot ``i`` again from ``initial``: its clock at zero, its plant at rest, its sensors seeded by
        ``seed`` (noise and gyro), its ``pushes`` timed from now (``@random`` over a run of ``horizon`` periods)."""
        rob, ph = self.robot, self.physics
        start = ph.data if ph.batch is None else self._scratch
        _start(rob, start, initial)
        if ph.batch is not None:
            mujoco.mj_getState(rob.model, start, ph.batch.state[i], mujoco.mjtState.mjSTATE_INTEGRATION)
            ph.batch.warning[i] = 0
        self.energy0[i] = start.energy[0] + start.energy[1]
        self.plant.reset_rows(i)
        self.encoders.angle[i] = self.encoders.speed[i] = 0.0
        s = self.sensors
        s.duty[i] = s.bus_voltage[i] = 0.0
        self._rngs[i] = np.random.default_rng(seed)
        self._noise_from[i] = 0
        self._draw_noise(i)
        if self.gyro is not None:
            s.gyro[i] = 0.0
            self._gyros.power_up(i, gyro_generator(seed))
        if self.accelerometer is not None:
            ph.forward(i)                                    # its sensors at the start, as a run's
            s.accelerometer[i] = 0.0
            self._accels.power_up(i, accelerometer_generator(seed))
        self._pushes[i] = push_schedule(pushes, rob.kind.name, rob.kind.planar, self.horizon * self.period, seed,
                                        self.period)
        self._pushing[i] = False
        self.pushed_work[i] = 0.0
        self.steps[i] = 0
        self.failure[i] = None

    def _draw_noise(self, i: int) -> None:
        """Robot ``i``'s next ``horizon`` periods of bus-voltmeter noise (as :class:`BusVoltmeter` draws a run's)."""
        sigma = self.params.sensors.voltage_noise
        if sigma > 0:
            self._noise[i] = self._rngs[i].normal(0.0, sigma, self.horizon)

    def sense(self, ids: np.ndarray) -> Sensors:
        """The robots ``ids``' readings at their times (encoders, bus voltage, gyro, accelerometer), in their rows of
        ``sensors``, which is returned (its ``time`` is the caller's to set)."""
        rob, enc, s = self.robot, self.encoders, self.sensors
        late = 0
        while late >= 0:            # a robot past its noise block: its next block, then the readings again
            late = _read_stepped(ids, self.steps, self._noise_from, self.horizon, self.qpos, rob.motor_hip_qpos,
                                 enc.counts_per_rad, enc.rate, self._noise, self.params.sensors.voltage_resolution,
                                 self.plant.bus, enc.angle, enc.speed, s.bus_voltage)
            if late >= 0:
                self._noise_from[late] += self.horizon
                self._draw_noise(late)
        if self.gyro is not None:
            rate_dof, rate_axis = self._rate_dofs
            self._true_rate[ids[:, None], rate_axis] = self.qvel[ids[:, None], rate_dof]  # the bodies' rates now
            s.gyro[ids] = self._gyros.read(self._true_rate, ids)[ids]
        if self.accelerometer is not None:
            s.accelerometer[ids] = self._accels.read(self._force, ids)[ids]
        return s

    def act(self, ids: np.ndarray, duty: np.ndarray) -> bool:
        """One period of the robots ``ids``: hold their rows of ``duty`` (R, 6; every row is copied to
        ``sensors.duty``, so the others' must be what they last commanded), push, step, check. A robot whose state
        stopped being physical, or that MuJoCo raised an error in, gets its ``failure``; returns whether one did."""
        ph, steps = self.physics, self.steps
        self.wired.begin(duty, ids, self.sensors.duty)
        for i in ids if any(self._pushes) else ():
            if self._pushing[i] or steps[i] in self._pushes[i]:
                self._push(int(i))
        chosen = None if ph.batch is None else ids.astype(np.int32)
        ph.step(chosen)
        for _ in range(self.substeps - 1):
            self.wired.between(ids)
            ph.step(chosen)
        wrong = _end_period(0, ids, *self._ending)
        steps[ids] += 1
        failed = bool(wrong or ph.failed)
        if failed:
            for i in np.flatnonzero(self._unsound):
                t = (steps[i] - 1) * self.period + self.period
                self.failure[i] = self._diagnose(int(i), t, float(self.plant.batch_energy[i, 0]))
            self._unsound[:] = self._ended[:] = False
            for i, message in ph.failed:
                if self.failure[i] is None:
                    self.failure[i] = SimulationDiverged((steps[i] - 1) * self.period + self.period,
                                                         f"MuJoCo: {message.strip()}")
            ph.failed.clear()
        return failed

    def _push(self, i: int) -> None:
        """Robot ``i``'s pushes of its current period on its body (the last period's lifted)."""
        xfrc, body, kind, k = self.physics.xfrc, self.robot.body_id, self.robot.kind, int(self.steps[i])
        xfrc[i, body, :3] = 0.0
        for force, impulse in self._pushes[i].get(k, ()):
            xfrc[i, body, :3] += force
            speed = float(np.hypot(self.qvel[i, kind.forward_dof], self.qvel[i, kind.vertical_dof]))
            self.pushed_work[i] += push_work(impulse, speed, self.params.body.mass)
        self._pushing[i] = k in self._pushes[i]


def _stacked(controllers: list[Controller]) -> Controller:
    """One controller over all robots: the controllers' own stack if they are of one type, else side by side."""
    kinds = {type(c) for c in controllers}
    return controllers[0].stack(controllers) if len(kinds) == 1 else PerRobot(controllers)


def _start(robot: RobotModel, data: mujoco.MjData, initial: InitialState) -> None:
    """Put ``data`` in the state a run starts from."""
    robot.set_standing(data, hip_angles=np.asarray(initial.hip_angles, dtype=float), height=initial.height,
                       pitch=initial.pitch, velocity=(initial.forward_speed, initial.vertical_speed),
                       pitch_rate=initial.pitch_rate)


@njit(cache=True, nogil=True)
def _read_sensors(k, t, qpos, qvel, hip_q, counts_per_rad, rate, noise, step_v, bus, angle, speed, measured,
                  log_qpos, log_qvel, log_scalars):  # pragma: no cover - compiled
    """Period k's readings of every robot (the encoders and the bus voltage's ADC, rhex.sensing.onboard), and its
    log row's state at t."""
    quantise_encoders(qpos, hip_q, counts_per_rad, rate if k > 0 else 0.0, angle, speed)
    for r in range(qpos.shape[0]):
        measured[r] = adc_reading(bus[r, 0], noise[r, k], step_v)
        log_qpos[k, r] = qpos[r]
        log_qvel[k, r] = qvel[r]
        log_scalars[k, r, 0] = t
        log_scalars[k, r, 4] = measured[r]


@njit(cache=True, nogil=True)
def _end_period(k, active, constants, duty, velocities, speed_index, joint_of_motor, state, bus, delivered, outputs,
                qpos, energy, energy0, pushed_work, z_adr, floor, leg_state, ends, done, unsound, ended, log_motor,
                log_scalars, log_energy, log_leg_state):  # pragma: no cover - compiled
    """The end of period k: the active robots' plant settles after the last substep (``constants`` to
    ``outputs``: :func:`rhex.actuation.plant.settle_robots`); every robot's log row of the plant and the
    controller; the active robots' checks: a state no longer physical (module docstring) marks ``unsound``
    and ``ended``, as does the last step. Returns how many ended."""
    settle_robots(constants, active, duty, velocities, speed_index, joint_of_motor, state, bus, delivered, outputs)
    for r in range(qpos.shape[0]):
        log_motor[k, r] = outputs[r]
        log_scalars[k, r, 1:4] = bus[r, 1:4]
        log_energy[k, r] = delivered[r]
        log_leg_state[k, r] = leg_state[r]
    count = 0
    for r in active:
        done[r] = k + 1
        gained = energy[r, 0] + energy[r, 1] - energy0[r]
        if not (qpos[r, z_adr] > floor and gained < delivered[r, 0] + pushed_work[r] + 1.0 + 0.01 * abs(energy0[r])):
            unsound[r] = True
        if unsound[r] or k + 1 >= ends[r]:
            ended[r] = True
            count += 1
    return count


@njit(cache=True, nogil=True)
def _read_stepped(ids, steps, noise_from, horizon, qpos, hip_q, counts_per_rad, rate, noise, step_v, bus, angle, speed,
                  measured):  # pragma: no cover - compiled
    """The robots ``ids``' readings at their own periods ``steps``: :func:`_read_sensors`'s, robot by robot (a
    robot's first reading has zero speed), without the log. Returns -1, or, reading nothing, a robot whose noise
    block (``noise`` from its period ``noise_from``) ends before its period."""
    for r in ids:
        if steps[r] - noise_from[r] >= horizon:
            return r
    for r in ids:
        k = steps[r]
        quantise_encoders(qpos[r:r + 1], hip_q, counts_per_rad, rate if k > 0 else 0.0, angle[r:r + 1],
                          speed[r:r + 1])
        measured[r] = adc_reading(bus[r, 0], noise[r, k - noise_from[r]], step_v)
    return -1
