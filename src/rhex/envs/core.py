"""The robots of an environment, stepped in lockstep: one for :class:`rhex.envs.PronkEnv`, N for the vector env.

Every robot runs on the runner's :class:`rhex.simulation.Stepper` (the batch runner's plant, sensors, pushes
and checks at 1 kHz, each robot on its own clock from its reset), so N robots stepped together go, to the bit,
through the periods each would go through alone. An environment step of a robot is a *task*: a stride or a
reset's start-up (gait mode), or ``periods`` periods of one action (duty mode). :meth:`Robots.run` advances
every robot with an unfinished task one period at a time, in one batch, until each has finished its own:

1. control: the pronk (gait mode; robots at the same time in one call, :class:`rhex.control.pronk.PronkController`
   stacked over the robots) or the action's duties held (duty mode, with Eq. 10 into the touchdown detectors);
2. the period through the plant and MuJoCo (:meth:`Stepper.act`), then the next period's readings
   (:meth:`Stepper.sense`): the observation is what the robot's computer has when the task ends;
3. the end of the task: the front group lifting off (gait), the action's periods done (duty), a fall (the body
   tilted past ``max_tilt`` or touching the ground), a divergence, or a stride that outlasts ``stride_timeout``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from rhex.control.closed_loop import ClosedLoopPronk
from rhex.control.pronk import FLIGHT, STANCE_1, STANCE_2, PronkController
from rhex.control.touchdown import ARMED, BLANKED, TouchdownDetector, advance_detectors
from rhex.envs.settings import EnvSettings, residual_limits
from rhex.errors import InputError
from rhex.estimation.motor_current import MotorCurrentEstimator
from rhex.model import build_model
from rhex.params import RobotParams, on_leg_set
from rhex.sensing.gyro import gyro_preset
from rhex.settings import Namer
from rhex.simulation import InitialState, Stepper, fitted_sensors
from rhex.simulation.pushes import pushes_of

NOISE_BLOCK = 1000          # periods of bus-voltmeter noise drawn at a time (the readings do not depend on it)
FLAT, OTHER = 0, 1          # the fall kernel's terrain: flat floor (corners only), or any other (probes, heights)
UPRIGHT, TILTED, STRUCK = 0, 1, 2


def robot_params(settings: EnvSettings, params: RobotParams | None) -> RobotParams:
    """``params`` (default: the thesis's) on the settings' leg set, surface and terrain, checked against them."""
    base = RobotParams() if params is None else params
    if not isinstance(base, RobotParams):
        raise InputError(f"params must be a rhex.params.RobotParams or None, got {params!r}")
    robot = on_leg_set(base, settings.legs).with_overrides({"ground.surface": settings.surface,
                                                            "ground.terrain": settings.terrain})
    settings.check_robot(robot, Namer(EnvSettings, False))
    return robot


class Robots:
    """``n`` robots of one environment (``settings``, ``params``), their tasks and what each step reports."""

    def __init__(self, settings: EnvSettings, params: RobotParams, n: int, *, workers: int = 1):
        self.settings, self.params, self.n = settings, params, n
        self.gait_mode = settings.action_mode == "gait"
        self.closed = settings.controller == "closed-loop"
        self.robot = build_model(params, settings.model)
        gyro = None if settings.gyro is None else gyro_preset(settings.gyro)        # what the observation holds
        fresh = self._pronk() if self.gait_mode else None                            # a reset robot's controller
        accelerometer = None if fresh is None else fitted_sensors(fresh)["accelerometer"]     # the closed loop's fusion
        self.stepper = st = Stepper(self.robot, n, gyro=gyro, accelerometer=accelerometer, workers=workers,
                                    horizon=NOISE_BLOCK)
        self.period = st.period
        self.pushes = pushes_of(settings.pushes, "pushes", planar=self.robot.kind.planar)
        self.estimator = MotorCurrentEstimator(params)
        self.limit = np.array(residual_limits(settings.residual))
        if self.gait_mode:
            self.pronk = PronkController.stack([self._pronk() for _ in range(n)])
            self._fresh = fresh.rows                             # a reset robot's controller rows
            self._crouch_time = fresh.gains.crouch_time          # the closed loop's launch crouches longer
            # the residual's base: the gait the pronk runs (the settings' Table 7; the closed loop's back lands steeper)
            self.base = self._fresh["gait"][0].reshape(-1).copy()
            self.state = self.pronk.rows["state"]
            self.duty = self.pronk.rows["duty"]
            self.fired = self.pronk.rows["fired"]
            self.staged = np.zeros((n, 5))                     # the back group's values, for its next liftoff
            self.pending = np.zeros(n, dtype=np.bool_)
            self.was = np.zeros((n, 2), dtype=np.int64)        # each group's state before this period's control
        else:
            self.periods = round(params.sim.control_rate / settings.control_rate)
            self.duty = np.zeros((n, 6))                       # each robot's action, held
            self.detector = TouchdownDetector(settings.touchdown, self.period, robots=n)
            td = settings.touchdown
            self._thresholds = (self.period, td.blanking_time, td.low_current, td.settle_time, td.high_current,
                                td.samples)
        self.flags = np.zeros((n, 6), dtype=np.bool_)           # touchdowns detected during the task
        self.begun = np.zeros(n, dtype=np.int64)               # the period the task began
        self.limit_steps = np.zeros(n, dtype=np.int64)         # its periods at most (a stall beyond)
        self.ended = np.zeros(n, dtype=np.bool_)               # the task's end came
        self.failure = [""] * n                                # why the robot's episode ended ("": it did not)
        self.x0, self.e0 = np.zeros(n), np.zeros(n)            # forward position and battery energy at the task's start
        terrain = self.robot.terrain
        half = self.robot.model.geom_size[self.robot.body_geom]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        if terrain.flat:
            self._probes, self._terrain = corners * half, FLAT
        else:     # the body box's corners and a 9 x 5 grid on its broad faces, as the log measures rough ground
            faces = np.array([[u, v, w] for u in np.linspace(-1, 1, 9) for v in np.linspace(-1, 1, 5) for w in (-1, 1)])
            self._probes, self._terrain = np.vstack([corners, faces]) * half, OTHER
        self._points = np.zeros((n, len(self._probes), 3))
        self._fall = np.zeros(n, dtype=np.int64)

    def _pronk(self) -> PronkController:
        s = self.settings
        if self.closed:
            return ClosedLoopPronk(self.params, s.loop_settings(), front=s.gait.front,
                                   back=s.gait.back, gains=s.gains, touchdown=s.touchdown, start_time=s.start_time)
        return PronkController(self.params, s.gait.front, s.gait.back, gains=s.gains, touchdown=s.touchdown,
                               start_time=s.start_time)

    # ----- tasks

    def begin_reset(self, i: int, rng: np.random.Generator) -> None:
        """Robot ``i`` from a new seeded start (``rng``: the environment's generator): standing, legs and pitch
        spread by ``reset_noise_scale``, its sensors seeded from ``rng``; gait mode, its task the start-up."""
        s, kind = self.settings, self.robot.kind
        spread = s.reset_noise_scale
        initial = InitialState(hip_angles=tuple(rng.uniform(-1, 1, kind.n_legs) * spread),
                               pitch=float(rng.uniform(-1, 1) * spread))
        self.stepper.reset(i, initial, seed=int(rng.integers(2 ** 31)), pushes=self.pushes)
        if self.gait_mode:
            for name, rows in self._fresh.items():
                self.pronk.rows[name][i] = rows[0]
            self.was[i] = self.state[i]
            self.pending[i] = False
            allowed = s.start_time + self._crouch_time + s.gait.front.sweep_time + s.stride_timeout
        else:
            self.duty[i] = 0.0
            d = self.detector
            d.state[i], d.timer[i], d.count[i], d.fired[i] = ARMED, 0.0, 0, False
            allowed = 0.0
        self.failure[i] = ""
        self._begin(i, allowed)
        self.stepper.sense(np.array([i]))

    def begin_step(self, i: int, action: np.ndarray) -> None:
        """Robot ``i``'s next step with ``action`` (clipped to the action space). A robot whose episode ended (a
        fall, a stall, a divergence, in a step or in a reset's start-up) stays where it is: the step takes no time
        and reports the same end."""
        action = np.asarray(action, dtype=float).reshape(-1)
        if action.shape != (10 if self.gait_mode else 6,) or not np.all(np.isfinite(action)):
            raise ValueError(f"the action must be {10 if self.gait_mode else 6} finite numbers, got {action!r}")
        if self.failure[i]:
            self._begin(i, 0.0)
        elif self.gait_mode:
            values = self.base + np.clip(action, -self.limit, self.limit)
            rows = self.pronk.rows
            gait = rows["gait"]
            if self.closed:     # theta_dot_1's residual on the base its speed law scales; each group keeps its scale
                base = rows["base_speed"][i]
                ratio = values[[1, 6]] / base
                base[:] = values[[1, 6]]
                values[1] = gait[i, 0, 1] * ratio[0]             # as the front group took it at this liftoff
                # the back group, in flight, keeps the scale it took; in stance it takes its own at its liftoff
                values[6] = math.nan if self.state[i, 1] in (STANCE_1, STANCE_2) else gait[i, 1, 1] * ratio[1]
            gait[i, 0] = values[:5]                            # the front group, from its flight on
            if self.state[i, 1] in (STANCE_1, STANCE_2):       # the back group, at its liftoff
                self.staged[i], self.pending[i] = values[5:], True
            else:
                gait[i, 1], self.pending[i] = values[5:], False
            self._begin(i, self.settings.stride_timeout)
        else:
            self.duty[i] = np.clip(action, -1.0, 1.0)
            self._begin(i, self.periods * self.period)

    def _begin(self, i: int, allowed: float) -> None:
        st = self.stepper
        self.begun[i] = st.steps[i]
        self.limit_steps[i] = int(round(allowed / self.period))
        self.ended[i] = False
        self.flags[i] = False
        self.x0[i] = st.qpos[i, self.robot.kind.x_qpos]
        self.e0[i] = st.battery_energy[i]

    def run(self, ids: np.ndarray) -> None:
        """Advance the robots ``ids`` in lockstep until each has ended its task (module docstring)."""
        st, s = self.stepper, self.settings
        active = np.asarray(ids, dtype=np.int64)
        active = active[self.limit_steps[active] > st.steps[active] - self.begun[active]]    # duty reset: no periods
        done = np.zeros(self.n, dtype=np.bool_)
        while active.size:
            self._control(active)
            failed = st.act(active, self.duty)
            st.sense(active)
            _falls(active, st.qpos, self.robot.kind.planar, self._probes, s.max_tilt, self._terrain, self._points,
                   self._fall)
            if self._terrain == OTHER:
                points = self._points[active]
                low = (points[..., 2] - self.robot.terrain.height(points[..., 0], points[..., 1])).min(axis=1)
                self._fall[active[(self._fall[active] == UPRIGHT) & (low <= 0.0)]] = STRUCK
            if failed:
                done[[i for i in active if st.failure[i] is not None]] = True
            if _ends(active, st.steps, self.begun, self.limit_steps, self._fall, not self.gait_mode, self.ended, done):
                for i in active[done[active]]:
                    self._close(int(i))
                active = active[~done[active]]
                done[:] = False

    def _control(self, active: np.ndarray) -> None:
        st, sensors = self.stepper, self.stepper.sensors
        if self.gait_mode:
            times = st.steps[active]
            groups = [active] if active.size == 1 or (times == times[0]).all() else \
                [active[times == k] for k in np.unique(times)]
            for group in groups:
                sensors.time = float(st.steps[group[0]] * self.period)
                self.pronk.driving = group
                self.pronk.step(sensors)
            stride_liftoffs(active, self.state, self.was, self.pending, self.staged, self.pronk.rows["gait"],
                            self.fired, self.flags, self.ended)
        else:
            current = self.estimator(sensors.duty, sensors.bus_voltage[:, None], sensors.leg_speed)
            d = self.detector
            _detect(active, current, *self._thresholds, d.state, d.timer, d.count, d.fired)
            self.flags[active] |= d.fired[active]

    def _close(self, i: int) -> None:
        """Robot ``i``'s task ended: why, if its episode ended with it (a divergence, a fall, or a stall: the
        task's time ran out before its end came)."""
        st, s = self.stepper, self.settings
        if st.failure[i] is not None:
            self.failure[i] = str(st.failure[i])
        elif self._fall[i] == TILTED:
            self.failure[i] = f"flip: body tilted past {math.degrees(s.max_tilt):.0f} deg"
        elif self._fall[i] == STRUCK:
            self.failure[i] = "the body hit the ground"
        elif not self.ended[i]:
            self.failure[i] = f"stalled: no liftoff of the front legs in {self.limit_steps[i] * self.period:g} s"
        self.ended[i] = True

    # ----- what a step reports

    def observation(self, i: int) -> np.ndarray:
        """Robot ``i``'s observation (:class:`rhex.envs.PronkEnv`'s table), a new array."""
        s = self.stepper.sensors
        parts = [s.leg_angle[i], s.leg_speed[i], s.duty[i],
                 self.estimator(s.duty[i], s.bus_voltage[i], s.leg_speed[i]), self.flags[i].astype(float),
                 [s.bus_voltage[i]]]
        if s.gyro is not None:
            parts.append(s.gyro[i])
        if self.settings.privileged:
            parts += [self.stepper.qpos[i, self._body_qpos], self.stepper.qvel[i, self._body_qvel]]
        return np.concatenate(parts)

    @property
    def _body_qpos(self) -> slice:
        return slice(0, 3 if self.robot.kind.planar else 7)

    @property
    def _body_qvel(self) -> slice:
        return slice(0, 3 if self.robot.kind.planar else 6)

    def outcome(self, i: int) -> tuple[float, bool, dict]:
        """Robot ``i``'s step: its reward, whether its episode ended (a fall, a stall, a divergence) and its info."""
        st, s = self.stepper, self.settings
        duration = float((st.steps[i] - self.begun[i]) * self.period)
        x = float(st.qpos[i, self.robot.kind.x_qpos])
        progress = x - float(self.x0[i])
        energy = float(st.battery_energy[i] - self.e0[i])
        terminated = bool(self.failure[i])
        forward = s.forward_weight * (s.target_speed * duration - abs(progress - s.target_speed * duration))
        reward_energy = -s.energy_weight * energy
        survive = 0.0 if terminated else s.survive_weight * duration
        info = {"x_position": x, "x_velocity": progress / duration if duration > 0 else 0.0,
                "time_s": st.time(i), "step_time_s": duration, "energy_j": energy,
                "power_w": energy / duration if duration > 0 else 0.0, "reward_forward": forward,
                "reward_energy": reward_energy, "reward_survive": survive, "failure": self.failure[i]}
        return forward + reward_energy + survive, terminated, info

    def reset_info(self, i: int) -> dict:
        """Robot ``i``'s info after a reset: where and when (s) its episode's first step starts."""
        st = self.stepper
        return {"x_position": float(st.qpos[i, self.robot.kind.x_qpos]), "time_s": st.time(i),
                "failure": self.failure[i]}


@njit(cache=True, nogil=True)
def _detect(ids, current, period, blanking_time, low_current, settle_time, high_current, samples, state, timer,
            count, fired):  # pragma: no cover - compiled
    """Duty mode: one period of the robots ``ids``' touchdown detectors (:mod:`rhex.control.touchdown`) on Eq. 10's
    ``current``; a detector that fires is blanked again at once, so that each firing is a new touchdown."""
    for r in ids:
        advance_detectors(current[r], period, blanking_time, low_current, settle_time, high_current, samples,
                          state[r], timer[r], count[r], fired[r])
        for i in range(state.shape[1]):
            if fired[r, i]:
                state[r, i], timer[r, i], count[r, i] = BLANKED, 0.0, 0


@njit(cache=True, nogil=True)
def _falls(ids, qpos, planar, probes, max_tilt, terrain, points, fall):  # pragma: no cover - compiled
    """Each robot of ``ids`` upright, TILTED (its pitch, or in 3D its pitch or roll of the z-y'-x'' angles, past
    ``max_tilt``: rhex.experiments.gait's flip) or STRUCK (the lowest of its body box's ``probes`` on or under
    the flat floor), from ``qpos``; on other terrain the probes' world ``points``, for the caller to measure."""
    rot = np.zeros((3, 3))
    for r in ids:
        if planar:
            pitch = qpos[r, 2]
            c, s = np.cos(pitch), np.sin(pitch)
            rot[0, 0], rot[0, 1], rot[0, 2] = c, 0.0, s
            rot[1, 0], rot[1, 1], rot[1, 2] = 0.0, 1.0, 0.0
            rot[2, 0], rot[2, 1], rot[2, 2] = -s, 0.0, c
            x, y, z = qpos[r, 0], 0.0, qpos[r, 1]
            tilt = abs(pitch)
        else:
            w, a, b, d = qpos[r, 3], qpos[r, 4], qpos[r, 5], qpos[r, 6]
            norm = np.sqrt(w * w + a * a + b * b + d * d)
            w, a, b, d = w / norm, a / norm, b / norm, d / norm
            rot[0, 0], rot[0, 1], rot[0, 2] = 1 - 2 * (b * b + d * d), 2 * (a * b - w * d), 2 * (a * d + w * b)
            rot[1, 0], rot[1, 1], rot[1, 2] = 2 * (a * b + w * d), 1 - 2 * (a * a + d * d), 2 * (b * d - w * a)
            rot[2, 0], rot[2, 1], rot[2, 2] = 2 * (a * d - w * b), 2 * (b * d + w * a), 1 - 2 * (a * a + b * b)
            x, y, z = qpos[r, 0], qpos[r, 1], qpos[r, 2]
            pitch = np.arcsin(min(1.0, max(-1.0, -rot[2, 0])))
            tilt = max(abs(pitch), abs(np.arctan2(rot[2, 1], rot[2, 2])))
        low = np.inf
        for p in range(probes.shape[0]):
            for j in range(3):
                points[r, p, j] = (x, y, z)[j] + rot[j, 0] * probes[p, 0] + rot[j, 1] * probes[p, 1] \
                    + rot[j, 2] * probes[p, 2]
            low = min(low, points[r, p, 2])
        if tilt > max_tilt:
            fall[r] = TILTED
        elif terrain == FLAT and low <= 0.0:
            fall[r] = STRUCK
        else:
            fall[r] = UPRIGHT


@njit(cache=True, nogil=True)
def stride_liftoffs(ids, state, was, pending, staged, gait, fired, flags, ended):  # pragma: no cover - compiled
    """Gait mode, after the pronk's period of the robots ``ids``: a front group that lifted off (STANCE_2 to
    FLIGHT) ends the stride; a back group that did takes its ``staged`` values (a NaN: the value the pronk gave it
    stands); the touchdowns fired join the step's ``flags``."""
    for r in ids:
        if was[r, 0] == STANCE_2 and state[r, 0] == FLIGHT:
            ended[r] = True
        if pending[r] and was[r, 1] == STANCE_2 and state[r, 1] == FLIGHT:
            for v in range(staged.shape[1]):
                if not np.isnan(staged[r, v]):
                    gait[r, 1, v] = staged[r, v]
            pending[r] = False
        was[r, 0], was[r, 1] = state[r, 0], state[r, 1]
        for i in range(fired.shape[1]):
            flags[r, i] = flags[r, i] or fired[r, i]


@njit(cache=True, nogil=True)
def _ends(ids, steps, begun, limit, fall, timed, ended, done):  # pragma: no cover - compiled
    """Which robots of ``ids`` end their task after this period (``done``; returns whether any does): its end came
    (``ended``; ``timed``: at its ``limit`` of periods, duty mode), it fell, or its limit ran out (a stall)."""
    count = 0
    for r in ids:
        reached = steps[r] - begun[r] >= limit[r]
        if timed and reached:
            ended[r] = True
        if ended[r] or reached or fall[r] != UPRIGHT:
            done[r] = True
        count += done[r]
    return count > 0
