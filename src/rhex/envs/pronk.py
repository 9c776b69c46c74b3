"""The pronking environments: one robot (:class:`PronkEnv`) and N robots in one batch (:class:`PronkVectorEnv`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rhex.control.pronk import PronkGait, ServoGains
from rhex.control.touchdown import TouchdownSettings
from rhex.envs.core import Robots, robot_params
from rhex.envs.render import SideView
from rhex.envs.settings import EnvSettings, GaitResidual, env_settings
from rhex.errors import InputError
from rhex.params import RobotParams

DEFAULTS = EnvSettings()
STRIDE = 0.22                   # s: a Table 7 stride on the four-bar legs (stance ~0.1 s, flight ~0.1 s), for render_fps
RENDER_MODES = ("rgb_array",)


class PronkEnv(gym.Env):
    r"""RHex pronking, after *Towards pronking with a hexapod robot* (§4.5-4.9), on rhex's simulator.

    ## Description
    The robot is the thesis's RHex (Table 9) on MuJoCo at 0.5 ms, driven at 1 kHz through its six PWM drives,
    motors and one battery (Eq. 1-9: ``rhex.actuation``); ``rhex/Pronk-v0`` is the sagittal model (§4.9: front,
    middle and rear legs, each a left/right pair), ``rhex/Pronk3D-v0`` the free-floating 3D one. The task is to
    pronk (all legs in stance together, then all in flight) forwards at a target speed on little energy. By
    default (``action_mode="gait"``) the thesis's open-loop pronking controller runs underneath (Fig. 39: touchdown
    from Eq. 10's current estimate, the two-speed protraction of Fig. 38), and the agent sets its gait once per
    stride; with ``action_mode="duty"`` the agent drives the six motors itself.

    ## Action Space
    ``action_mode="gait"``: one step is one stride, from a liftoff of the front legs (1, 2, 4, 5) to their next.
    The action is a residual on both leg groups' Table 7 values, a ``Box(-limit, limit, (10,), float32)`` in SI
    units, added to ``gait`` (default Table 7) and clipped to the box:

    | Num | Table 7 value (group) | Unit | Default | Limit (``residual``) |
    |-----|-----------------------|------|---------|----------------------|
    | 0 | theta_td, touchdown angle (front four) | rad | 0.314 (18 deg) | 0.0873 (5 deg) |
    | 1 | theta_dot_1, first protraction speed (front) | rad/s | 9.77 (560 deg/s) | 2.09 (120 deg/s) |
    | 2 | theta_dot_2, second protraction speed (front) | rad/s | 3.14 (180 deg/s) | 2.09 (120 deg/s) |
    | 3 | alpha, fraction of the sweep at theta_dot_1 (front) | 1 | 0.33 | 0.15 |
    | 4 | t_swp, stance sweep time (front) | s | 0.13 | 0.03 |
    | 5-9 | the same for the back two legs (3, 6) | | 15 deg, 480 deg/s, 180 deg/s, 0.33, 0.13 s | as 0-4 |

    The front group's values hold from the stride's flight on (its retraction to -theta_td and its next stance);
    the back group's from its own next liftoff, or at once if it is in flight. The pronk's PD servo, touchdown
    detectors and state machine (``rhex.control.pronk``) run at 1 kHz underneath. With
    ``controller="closed-loop"`` the closed loop of ``rhex.control.closed_loop`` runs there instead, commanded
    ``target_speed``: the residual then acts on its set-points, theta_dot_1's on the base value its speed law
    scales (each group's theta_dot_1 is that times the scale the group took at its liftoff), and the back group's
    theta_td on 14 deg (the closed loop's back trim under the 15 deg above). Its speed schedule runs its own gait
    for the command: below 1 m/s Table 7's slowed, above it the fast row's with its own servo gains; the residual
    is on that gait's values.

    ``action_mode="duty"``: six PWM duties in [-1, 1] (``Box(-1, 1, (6,), float32)``, motors 1-6 as legs 1-6),
    each held for ``1 / control_rate`` s (default 100 Hz: ten 1 kHz periods) through the same drives and motors.

    ## Observation Space
    What the robot's computer has (``rhex.control.interface.Sensors``; it never sees the true currents or
    contacts), a ``Box`` of float64, at the end of the step:

    | Num | Observation | Unit |
    |-----|-------------|------|
    | 0-5 | hip encoder angle of legs 1-6 (whole counts; 0 straight down, + the walking direction) | rad |
    | 6-11 | hip encoder speed (count difference at 1 kHz) | rad/s |
    | 12-17 | the duties last commanded | 1 |
    | 18-23 | each motor's current estimated from them (Eq. 10, ``rhex.estimation.motor_current``) | A |
    | 24-29 | 1 if the leg's touchdown detector fired during the step (gait mode: the pronk's; duty mode: the same detectors, re-armed after each touchdown), else 0 | 1 |
    | 30 | the measured bus voltage (12-bit ADC) | V |
    | 31-33 | the gyro's rates about the body's x, y, z axes (``gyro``, default the VG941-3D of Table 4, raw, with its 11 ms delay; absent with ``gyro=None``) | rad/s |

    ``privileged=True`` appends the body's true state: sagittal x, z, pitch (+ nose down), their rates (m, rad,
    m/s, rad/s); 3D x, y, z, the attitude quaternion (w, x, y, z), the linear velocity (world axes) and the angular
    velocity (body axes). ``observation_names`` names every entry; ``settings`` and ``params`` hold the
    arguments, checked, and the robot's parameters.

    ## Rewards
    Each term is a rate times the step's duration dt, so an episode's return is an integral over time whatever
    its steps' lengths: with dx the body's forward progress over the step and E the energy the battery delivered
    in it (the plant's electrical energy, J),

    - *reward_forward* = ``forward_weight * (v_t dt - |dx - v_t dt|)``: the progress itself up to the target speed
      v_t = ``target_speed`` (default 0.97 m/s, Table 6), less the excess beyond it;
    - *reward_energy* = ``-energy_weight * E`` (137 W of pronking costs 0.14 per second at the default 1e-3 /J);
    - *reward_survive* = ``survive_weight * dt`` for a step that does not end in a fall.

    The reward is their sum; ``info`` holds each term with ``x_position`` (m), ``x_velocity`` (dx / dt, m/s),
    ``time_s`` (since the reset), ``step_time_s`` (dt), ``energy_j``, ``power_w`` and ``failure`` (why the
    episode ended, or "").

    ## Starting State
    Standing on its springs at rest (the runs' start), the body's pitch and each leg's angle drawn uniformly
    within +-``reset_noise_scale`` (default 1 deg, the speed trials' spread), the sensors' noise seeded from the
    environment's generator: ``reset(seed=s)`` gives the same episode every time. In gait mode the reset runs the
    start-up, standing for ``start_time``, the crouch and the first stance, to the first liftoff of the front
    legs (0.73 s by default): the first action sets the first flight's stride.

    ## Episode End
    ### Termination
    A fall: the body tilted past ``max_tilt`` (default 45 deg, ``rhex.experiments.gait.FLIP_PITCH``: its pitch,
    and in 3D also its roll) or the body box touching the ground (checked every 1 ms); a stall (gait mode: no
    liftoff of the front legs within ``stride_timeout``, e.g. a landing the detectors missed); or a divergence of
    the simulation (``rhex.simulation``'s checks). ``info["failure"]`` says which.
    ### Truncation
    ``max_episode_steps`` at registration: 100 steps (100 strides, about 22 s of pronking). In duty mode give
    your own: ``gym.make("rhex/Pronk-v0", action_mode="duty", max_episode_steps=1000)`` is 10 s at 100 Hz.

    ## Arguments
    ```python
    import gymnasium as gym
    import rhex.envs
    env = gym.make("rhex/Pronk-v0", terrain="rough:1", surface="tile", render_mode="rgb_array")
    ```

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | `model` | **str** | `"sagittal"` | `"sagittal"` or `"3d"` (`rhex/Pronk3D-v0` sets it) |
    | `action_mode` | **str** | `"gait"` | `"gait"` (a residual on Table 7 per stride) or `"duty"` (six duties) |
    | `controller` | **str** | `"table7"` | gait mode: the pronk underneath, `"table7"` (the thesis's open loop) or `"closed-loop"` (commanded `target_speed`; needs `gyro` `"vg941-3d"`, its calibration's, and `start_time` >= 0.1 s) |
    | `control_rate` | **float** | `100.0` | duty mode: actions per second, dividing the 1 kHz loop (Hz) |
    | `legs` | **str** | `"four-bar"` | the leg set (`rhex.params.LEG_SETS`: `"four-bar"`, RHex's pronking legs, or `"radial"`) |
    | `surface` | **str** | `"linoleum"` | the floor (§4.7): `"linoleum"`, `"tile"`, `"carpet"`, `"snow"` |
    | `terrain` | **str** | `"flat"` | the ground ahead: `"flat"`, `"slope:DEG"`, `"step:HEIGHT_CM@X_M"`, `"rough:RMS_CM[:SEED]"` |
    | `pushes` | **Sequence[str]** | `()` | impulses on the body, `"J@T[:DIR]"`: N*s at T s after each reset, DIR `x`, `-x`, `z`, `-z` (3D: `y`, `-y`) |
    | `params` | **RobotParams \| None** | `None` | the robot's parameters (default Table 9's), before the leg set, surface and terrain |
    | `gait` | **PronkGait** | Table 7 | the gait the residual acts on (`rhex.control.pronk`) |
    | `residual` | **GaitResidual** | see Action Space | the residual's limit per Table 7 value (`rhex.envs.GaitResidual`) |
    | `gains` | **ServoGains** | the pronk's | the pronk's servo gains and crouch time |
    | `touchdown` | **TouchdownSettings** | the pronk's | the touchdown detectors' thresholds (§4.5, Fig. 36) |
    | `start_time` | **float** | `0.2` | gait mode: standing time before the pronk starts (s) |
    | `gyro` | **str \| None** | `"vg941-3d"` | the gyro fitted (Table 4: `"enc-03j"`, `"env-05h"`, `"rd2100"`, `"vg941-3d"`), or None |
    | `pitch_fusion_time` | **float \| None** | `None` | closed loop: its pitch estimate corrected toward the accelerometer's gravity with this time constant (s; the `mems-10g` accelerometer then fitted, not observed), or None: the gyro alone |
    | `privileged` | **bool** | `False` | add the body's true state to the observation |
    | `target_speed` | **float** | `0.97` | the forward speed rewarded up to (m/s) |
    | `forward_weight` | **float** | `1.0` | weight of reward_forward (1/m) |
    | `energy_weight` | **float** | `1e-3` | weight of reward_energy (1/J) |
    | `survive_weight` | **float** | `1.0` | weight of reward_survive (1/s) |
    | `max_tilt` | **float** | `0.785` | a fall: the body's pitch (3D: or roll) past this (rad) |
    | `stride_timeout` | **float** | `1.0` | gait mode: a stride longer than this is a stall (s) |
    | `reset_noise_scale` | **float** | `0.0175` | the start's spread of body pitch and leg angles (rad) |
    | `render_mode` | **str \| None** | `None` | `"rgb_array"`: `render()` returns the side view (MuJoCo's offscreen renderer) |
    | `width`, `height` | **int** | `480`, `320` | the frame's size in pixels (at most 1280 x 720) |

    A bad argument raises one ``ValueError`` (``rhex.errors.InputError``) naming it and what is allowed.

    ## Version History
    * v0: the first version.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": round(1 / STRIDE)}

    def __init__(self, *, model: str = DEFAULTS.model, action_mode: str = DEFAULTS.action_mode,
                 controller: str = DEFAULTS.controller,
                 control_rate: float = DEFAULTS.control_rate, legs: str = DEFAULTS.legs,
                 surface: str = DEFAULTS.surface, terrain: str = DEFAULTS.terrain,
                 pushes: Sequence[str] = DEFAULTS.pushes, params: RobotParams | None = None,
                 gait: PronkGait = DEFAULTS.gait, residual: GaitResidual = DEFAULTS.residual,
                 gains: ServoGains = DEFAULTS.gains, touchdown: TouchdownSettings = DEFAULTS.touchdown,
                 start_time: float = DEFAULTS.start_time, gyro: str | None = DEFAULTS.gyro,
                 pitch_fusion_time: float | None = DEFAULTS.pitch_fusion_time,
                 privileged: bool = DEFAULTS.privileged, target_speed: float = DEFAULTS.target_speed,
                 forward_weight: float = DEFAULTS.forward_weight, energy_weight: float = DEFAULTS.energy_weight,
                 survive_weight: float = DEFAULTS.survive_weight, max_tilt: float = DEFAULTS.max_tilt,
                 stride_timeout: float = DEFAULTS.stride_timeout,
                 reset_noise_scale: float = DEFAULTS.reset_noise_scale, render_mode: str | None = None,
                 width: int = 480, height: int = 320):
        arguments = {k: v for k, v in locals().items() if k in EnvSettings.__dataclass_fields__}    # the settings'
        self._robots = _robots(arguments, params, 1, 1)
        self.action_space, self.observation_space = self._setup(self, self._robots, render_mode, width, height)
        self._view: SideView | None = None
        self._first = np.zeros(1, dtype=np.int64)

    @staticmethod
    def _setup(env: Any, robots: Robots, render_mode: str | None, width: int, height: int
               ) -> tuple[spaces.Box, spaces.Box]:
        """The render settings and metadata shared by the single and the vector environment; one robot's action
        and observation spaces."""
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise InputError(f"render_mode = {render_mode!r} is not allowed; choose one of: "
                             f"{', '.join(RENDER_MODES)}, or None")
        for name, value, most in (("width", width, 1280), ("height", height, 720)):
            if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= most:
                raise InputError(f"{name} = {value!r} is out of range; allowed: a whole number of pixels from 16 "
                                 f"to {most} (the scene's offscreen buffer)")
        env.render_mode, env._size = render_mode, (width, height)
        env.settings, env.params = robots.settings, robots.params
        env.observation_names = observation_names(robots)
        dt = STRIDE if robots.gait_mode else 1.0 / robots.settings.control_rate
        env.metadata = {**env.metadata, "render_fps": max(1, round(1 / dt))}
        return action_space(robots), observation_space(env.observation_names)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        robots = self._robots
        robots.begin_reset(0, self.np_random)
        robots.run(self._first)
        return robots.observation(0), robots.reset_info(0)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        robots = self._robots
        robots.begin_step(0, action)
        robots.run(self._first)
        reward, terminated, info = robots.outcome(0)
        # truncated=False: the TimeLimit wrapper gym.make adds truncates
        return robots.observation(0), reward, terminated, False, info

    def render(self) -> np.ndarray | None:
        """The side view of the robot now (``render_mode="rgb_array"``), a (height, width, 3) uint8 array."""
        if self.render_mode is None:
            gym.logger.warn('render() needs a render mode: e.g. gym.make("rhex/Pronk-v0", render_mode="rgb_array")')
            return None
        if self._view is None:
            self._view = SideView(self._robots.robot, *self._size)
        return self._view.frame(self._robots.stepper.qpos[0])

    def close(self) -> None:
        if self._view is not None:
            self._view.close()
            self._view = None


class PronkVectorEnv(VectorEnv):
    """``num_envs`` pronking robots stepped in lockstep as one batch (the runner's batch physics, MuJoCo's batch on
    ``workers`` threads); to the bit ``num_envs`` :class:`PronkEnv` s, robot i seeded ``seed + i`` (tested).

    Takes :class:`PronkEnv`'s keyword arguments, and ``max_episode_steps`` (None: no time limit; ``gym.make_vec``
    passes the registration's): a robot whose episode ends is reset at its next step (Gymnasium's next-step
    autoreset: that step's action is ignored and it reports the reset). In gait mode a step lasts until every
    robot has ended its stride; robots done early wait, unstepped."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": round(1 / STRIDE),
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, max_episode_steps: int | None = None, workers: int = 1,
                 params: RobotParams | None = None, render_mode: str | None = None, width: int = 480,
                 height: int = 320, **arguments: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError(f"num_envs = {num_envs!r} is out of range; allowed: a whole number >= 1")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool)
                                              or not isinstance(max_episode_steps, int) or max_episode_steps < 1):
            raise InputError(f"max_episode_steps = {max_episode_steps!r} is out of range; allowed: a whole number "
                             f">= 1, or None")
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise InputError(f"workers = {workers!r} is out of range; allowed: a whole number >= 1 (MuJoCo's threads)")
        unknown = sorted(set(arguments) - set(EnvSettings.__dataclass_fields__))
        if unknown:
            raise InputError(f"unknown argument {unknown[0]!r}; PronkVectorEnv takes PronkEnv's: "
                             f"{', '.join(EnvSettings.__dataclass_fields__)}, params, render_mode, width, height, "
                             f"and num_envs, max_episode_steps, workers")
        self.num_envs, self.max_episode_steps = num_envs, max_episode_steps
        self._robots = _robots(arguments, params, num_envs, workers)
        self.single_action_space, self.single_observation_space = PronkEnv._setup(self, self._robots, render_mode,
                                                                                  width, height)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._all = np.arange(num_envs, dtype=np.int64)
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._views: list[SideView] = []

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Every robot from a new start; ``seed``: robot i's is ``seed + i`` (or ``seed[i]``; None: each robot
        goes on with its own generator, a fresh one the first time)."""
        n = self.num_envs
        seeds = [None] * n if seed is None else [seed + i for i in range(n)] if isinstance(seed, int) else list(seed)
        if len(seeds) != n:
            raise InputError(f"seed lists {len(seeds)} seeds; allowed: one per robot ({n}), one int, or None")
        super().reset(seed=seed if isinstance(seed, int) else None)
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(s)[0]
            self._robots.begin_reset(i, self._rngs[i])
        self._robots.run(self._all)
        self._steps[:] = 0
        self._autoreset[:] = False
        infos: dict[str, Any] = {}
        for i in range(n):
            infos = self._add_info(infos, self._robots.reset_info(i), i)
        return self._observations(), infos

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        robots, n = self._robots, self.num_envs
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {actions.shape}")
        resetting = self._autoreset.copy()
        for i in range(n):
            if resetting[i]:
                robots.begin_reset(i, self._rngs[i])
            else:
                robots.begin_step(i, actions[i])
        robots.run(self._all)
        rewards = np.zeros(n)
        terminations, truncations = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        infos: dict[str, Any] = {}
        for i in range(n):
            if resetting[i]:
                self._steps[i] = 0
                info = robots.reset_info(i)
            else:
                rewards[i], terminations[i], info = robots.outcome(i)
                self._steps[i] += 1
                truncations[i] = self.max_episode_steps is not None and self._steps[i] >= self.max_episode_steps
            infos = self._add_info(infos, info, i)
        self._autoreset = terminations | truncations
        return self._observations(), rewards, terminations, truncations, infos

    def _observations(self) -> np.ndarray:
        return np.stack([self._robots.observation(i) for i in range(self.num_envs)])

    def render(self) -> tuple[np.ndarray, ...] | None:
        """Each robot's side view (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn('render() needs a render mode: e.g. gym.make_vec("rhex/Pronk-v0", render_mode="rgb_array")')
            return None
        if not self._views:
            self._views = [SideView(self._robots.robot, *self._size)]
        return tuple(self._views[0].frame(self._robots.stepper.qpos[i]) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        for view in self._views:
            view.close()
        self._views = []


def _robots(arguments: dict[str, Any], params: RobotParams | None, n: int, workers: int) -> Robots:
    settings = env_settings(**arguments)
    return Robots(settings, robot_params(settings, params), n, workers=workers)


def action_space(robots: Robots) -> spaces.Box:
    """Gait mode: the residual's box (SI, both groups); duty mode: six duties in [-1, 1]."""
    if robots.gait_mode:
        return spaces.Box(-robots.limit.astype(np.float32), robots.limit.astype(np.float32), dtype=np.float32)
    return spaces.Box(-1.0, 1.0, (6,), dtype=np.float32)


def observation_names(robots: Robots) -> tuple[str, ...]:
    """The observation's entries, named (:class:`PronkEnv`'s table)."""
    legs = range(1, 7)
    names = [f"leg{i}_encoder_angle_rad" for i in legs] + [f"leg{i}_encoder_speed_radps" for i in legs]
    names += [f"leg{i}_duty" for i in legs] + [f"leg{i}_current_estimate_a" for i in legs]
    names += [f"leg{i}_touchdown" for i in legs] + ["measured_bus_voltage_v"]
    if robots.settings.gyro is not None:
        names += [f"gyro_{axis}_radps" for axis in "xyz"]
    if robots.settings.privileged:
        if robots.robot.kind.planar:
            names += ["x_m", "z_m", "pitch_rad", "vx_mps", "vz_mps", "pitch_rate_radps"]
        else:
            names += ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "vx_mps", "vy_mps", "vz_mps",
                      "roll_rate_radps", "pitch_rate_radps", "yaw_rate_radps"]
    return tuple(names)


def observation_space(names: tuple[str, ...]) -> spaces.Box:
    """Duties within [-1, 1], touchdown flags 0 or 1, the rest unbounded."""
    low = np.array([-1.0 if n.endswith("_duty") else 0.0 if n.endswith("_touchdown") else -math.inf for n in names])
    high = np.array([1.0 if n.endswith(("_duty", "_touchdown")) else math.inf for n in names])
    return spaces.Box(low, high, dtype=np.float64)
