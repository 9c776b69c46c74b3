"""``rhex/Pronk-v0`` with ``controller="closed-loop"``: the closed loop of rhex.control.closed_loop under gait mode's
residual. A zero residual is the closed loop's own run to the bit; a residual on theta_dot_1 moves the base value
its speed law scales."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import rhex.envs  # noqa: F401  (registers the environments)
from rhex.control.closed_loop import ClosedLoopPronk, ClosedLoopSettings
from rhex.control.pronk import FLIGHT, STANCE_1, STANCE_2
from rhex.envs import EnvSettings
from rhex.errors import InputError
from rhex.model.kinds import model_kind
from rhex.params import RobotParams
from rhex.simulation import InitialState, Simulation, fitted_sensors

DURATION = 3.0
# no bus-voltage noise: with a gyro, an episode's generator draws the noise in blocks between the gyro's draws,
# a run's before them (rhex.simulation.Stepper), so only without it do the two agree past the first block
QUIET = RobotParams().with_overrides({"sensors.voltage_noise": 0.0})


def _episode(env, action, seed):
    """Strides until DURATION: the body's state at each stride's end, and the times."""
    env.reset(seed=seed)
    stepper, states, times = env.unwrapped._robots.stepper, [], []
    while True:
        _, _, terminated, _, info = env.step(action)
        if info["time_s"] >= DURATION or terminated:
            return states, times, terminated
        states.append(stepper.qpos[0].copy())
        times.append(info["time_s"])


def test_a_zero_residual_is_the_closed_loops_own_run_to_the_bit():
    """With the gyro alone, and with the accelerometer's gravity fused into the pitch estimate (which moves it)."""
    ends = []
    for fusion in (None, 2.0):
        env = gym.make("rhex/Pronk-v0", controller="closed-loop", target_speed=0.9, params=QUIET,
                       pitch_fusion_time=fusion)
        states, times, terminated = _episode(env, np.zeros(10, dtype=np.float32), seed=3)
        assert len(states) >= 5 and not terminated
        rng, spread = seeding.np_random(3)[0], EnvSettings().reset_noise_scale       # the reset's draws
        initial = InitialState(hip_angles=tuple(rng.uniform(-1, 1, model_kind("sagittal").n_legs) * spread),
                               pitch=float(rng.uniform(-1, 1) * spread))
        settings = env.unwrapped.settings
        loop = ClosedLoopPronk(env.unwrapped.params, ClosedLoopSettings(speed=0.9, pitch_fusion_time=fusion),
                               front=settings.gait.front, back=settings.gait.back, start_time=settings.start_time)
        log = Simulation(env.unwrapped.params, seed=int(rng.integers(2 ** 31)), **fitted_sensors(loop)).run(
            loop, DURATION, initial=initial)
        rows = [round(t / log.period) for t in times]
        liftoffs = np.flatnonzero((log.leg_state[:-1, 0] == STANCE_2) & (log.leg_state[1:, 0] == FLIGHT)) + 1
        assert np.array_equal(liftoffs[1:len(rows) + 1] + 1, rows)     # each stride ends the period after a liftoff
        assert all(np.array_equal(log.qpos[k], q) for k, q in zip(rows, states))
        ends.append(log.qpos[log.n - 1])
    assert not np.array_equal(*ends)


def test_a_residual_on_theta_dot_1_moves_the_base_its_speed_law_scales():
    env = gym.make("rhex/Pronk-v0", controller="closed-loop")
    env.reset(seed=1)
    robots = env.unwrapped._robots
    for _ in range(5):            # (in this seed's fifth stride the back group misses a touchdown: no liftoff)
        env.step(np.zeros(10, dtype=np.float32))
    rows = robots.pronk.rows
    action = np.zeros(10)
    action[1], action[6] = 1.0, -0.5
    scale = rows["pending"][0, 0]                        # the front group's, taken at the liftoff that ended the stride
    back_scale = rows["gait"][0, 1, 1] / rows["base_speed"][0, 1]      # the back group's, taken at its last liftoff
    back_in_flight = robots.state[0, 1] not in (STANCE_1, STANCE_2)
    assert scale != 1.0                                  # the speed law has acted
    robots.begin_step(0, action)
    base = np.array([robots.base[1] + 1.0, robots.base[6] - 0.5])
    assert rows["base_speed"][0] == pytest.approx(base)
    assert rows["gait"][0, 0, 1] == pytest.approx(base[0] * scale)          # each group keeps the scale it took
    if back_in_flight:
        assert rows["gait"][0, 1, 1] == pytest.approx(base[1] * back_scale)
    else:
        assert np.isnan(robots.staged[0, 1])                                 # it takes its own at its liftoff
    back_liftoff = rows["liftoff"][0, 1]
    robots.run(np.array([0]))
    assert rows["liftoff"][0, 1] > back_liftoff         # the back group lifted off in the stride
    assert rows["pending"][0, 0] != scale                # the next stride's scale, of the new base
    assert rows["gait"][0, 0, 1] == pytest.approx(base[0] * rows["pending"][0, 0])
    assert rows["gait"][0, 1, 1] == pytest.approx(base[1] * scale)          # the back lifted off in the stride


@pytest.mark.parametrize("arguments, words", [
    ({"controller": "closed-loop", "gyro": None}, "reads the gyro"),
    ({"controller": "closed-loop", "gyro": "enc-03j"}, "its calibration is of; allowed with gyro = 'vg941-3d'"),
    ({"pitch_fusion_time": 2.0}, "allowed with controller = 'closed-loop'"),
    ({"controller": "closed-loop", "pitch_fusion_time": 0.0}, "pitch_fusion_time"),
    ({"controller": "closed-loop", "action_mode": "duty"}, "gait mode's residual"),
    ({"controller": "closed-loop", "start_time": 0.05}, "0.1 s or more"),
    ({"controller": "raibert"}, "controller"),
])
def test_a_closed_loop_environment_needs_gait_mode_the_gyro_and_time_to_stand(arguments, words):
    with pytest.raises(InputError, match=words):
        gym.make("rhex/Pronk-v0", **arguments)
