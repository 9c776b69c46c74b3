"""A policy's pronk (:mod:`rhex.envs.policy`) is ``rhex/Pronk-v0``'s gait mode as a controller: a zero residual is
Table 7's pronk to the bit in the speed trials, and a policy's run goes through the environment's episode, the
same observations at the same periods and the same body states, to the bit."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

from rhex.control.interface import PerRobot
from rhex.control.pronk import FLIGHT, STANCE_2, PronkController
from rhex.envs import EnvSettings
from rhex.envs.core import robot_params
from rhex.envs.policy import PolicyPronk, policy_controller
from rhex.errors import InputError
from rhex.experiments.speed_trials import TrialSettings, timed_runs
from rhex.model.kinds import model_kind
from rhex.simulation import InitialState, Simulation, fitted_sensors

TRIALS = TrialSettings(runs=2, timeout=6.0)


class Recording:
    """A policy that records what it saw and when: ``act(observation)`` gives the action."""

    def __init__(self, act):
        self.act, self.seen = act, []

    def __call__(self, observation):
        self.seen.append(observation.copy())
        return self.act(observation)


def front_liftoffs(leg_state):
    """Log rows where leg 1 (of the front group) goes from its second stance phase into flight."""
    return np.flatnonzero((leg_state[:-1, 0] == STANCE_2) & (leg_state[1:, 0] == FLIGHT)) + 1


@pytest.mark.parametrize("surface", ["linoleum", "carpet"])
def test_a_zero_residual_is_table7_to_the_bit_in_the_speed_trials(surface):
    settings = EnvSettings(surface=surface)
    params = robot_params(settings, None)
    table7 = timed_runs(params, range(TRIALS.runs), TRIALS, lambda p, t: PronkController(p, start_time=t))
    policy = Recording(lambda obs: np.zeros(10))
    learned = timed_runs(params, range(TRIALS.runs), TRIALS, policy_controller(policy, settings))
    for a, b in zip(table7, learned):
        assert a.log.n == b.log.n and np.array_equal(a.log.qpos, b.log.qpos)
        assert np.array_equal(a.log.leg_state, b.log.leg_state) and repr(a.row) == repr(b.row)
        strides = len(front_liftoffs(b.log.leg_state))
        assert b.controller.strides in (strides - 1, strides) and strides > 10     # the last may end the run
    assert len(policy.seen) == sum(run.controller.strides for run in learned)
    assert all(obs.shape == (34,) for obs in policy.seen)


def env_start(seed, kind="sagittal"):
    """The start and sensor seed of ``PronkEnv.reset(seed=seed)``: its generator's first draws."""
    rng, spread = seeding.np_random(seed)[0], EnvSettings().reset_noise_scale
    initial = InitialState(hip_angles=tuple(rng.uniform(-1, 1, model_kind(kind).n_legs) * spread),
                           pitch=float(rng.uniform(-1, 1) * spread))
    return initial, int(rng.integers(2 ** 31))


def feedback(limit):
    """A policy that reacts to what it sees: the residual a fixed map of the observation, within the limits."""
    weights = np.random.default_rng(7).normal(0.0, 0.3, (10, 34))

    def act(obs):
        scaled = np.r_[obs[:30] / 10.0, obs[30] / 24.0 - 1.0, obs[31:] / 5.0]
        return (limit * np.tanh(weights[:, :obs.size] @ scaled)).astype(np.float32)

    return act


@pytest.mark.parametrize("gyro, duration", [(None, 3.0), ("vg941-3d", 1.0)])
@pytest.mark.parametrize("kind", ["constant", "feedback"])
def test_a_policys_run_is_the_environments_episode_to_the_bit(gyro, duration, kind):
    """1 s with the gyro: past its first 1000 periods the environment draws the bus noise after the gyro's
    power-up, a run before it (rhex.simulation.Stepper)."""
    env = gym.make("rhex/Pronk-v0", gyro=gyro)
    limit = env.action_space.high / 2
    act = (lambda obs: np.float32([0.05, -1.0, 1.5, 0.1, -0.02, -0.06, 2.0, -1.0, -0.1, 0.03])) \
        if kind == "constant" else feedback(limit)
    seed = 2
    obs, info = env.reset(seed=seed)
    seen, times, states = [obs], [info["time_s"]], []
    stepper = env.unwrapped._robots.stepper
    while True:
        obs, _, terminated, _, info = env.step(act(obs))
        if info["time_s"] >= duration or terminated:
            break
        seen.append(obs)
        times.append(info["time_s"])
        states.append(stepper.qpos[0].copy())
    assert len(seen) >= (6 if gyro is None else 1) and not terminated

    initial, noise_seed = env_start(seed)
    policy = Recording(act)
    controller = PolicyPronk(env.unwrapped.params, policy, env.unwrapped.settings)
    log = Simulation(env.unwrapped.params, seed=noise_seed, **fitted_sensors(controller)).run(
        controller, duration, initial=initial)
    calls = len(policy.seen)
    assert calls == len(seen)
    assert all(np.array_equal(a, b) for a, b in zip(policy.seen, seen))
    rows = [round(t / log.period) for t in times]
    assert np.array_equal(front_liftoffs(log.leg_state)[:calls] + 1, rows)     # each the period after a liftoff
    assert all(np.array_equal(log.qpos[k], q) for k, q in zip(rows[1:], states))
    gait = controller.pronk.rows["gait"][0]
    expected = controller.base + np.clip(np.asarray(act(seen[-1]), dtype=float), -controller.limit, controller.limit)
    assert np.array_equal(gait[0], expected[:5])          # the last action's front values, held


def test_the_residual_moves_the_gait_in_the_trials():
    """A longer, steeper touchdown: the same runs go otherwise, and the gait rows hold the residual's values."""
    settings = EnvSettings()
    params = robot_params(settings, None)
    action = np.zeros(10)
    action[[0, 5]] = math.radians(5)
    runs = timed_runs(params, [0], TRIALS, policy_controller(lambda obs: action, settings))
    table7 = timed_runs(params, [0], TRIALS, lambda p, t: PronkController(p, start_time=t))
    gait = runs[0].controller.pronk.rows["gait"][0]
    assert gait[0, 0] == pytest.approx(math.radians(23)) and gait[1, 0] == pytest.approx(math.radians(20))
    assert not np.array_equal(runs[0].log.qpos[-1], table7[0].log.qpos[-1])


@pytest.mark.parametrize("settings, words", [
    (EnvSettings(action_mode="duty"), ["action_mode", "gait mode"]),
    (EnvSettings(privileged=True), ["privileged", "true body state"])])
def test_a_policy_pronk_needs_gait_mode_and_the_robot_computers_readings(settings, words):
    params = robot_params(EnvSettings(), None)
    with pytest.raises(InputError) as caught:
        PolicyPronk(params, lambda obs: np.zeros(10), settings)
    assert all(w in str(caught.value) for w in words)


def test_a_policy_observing_the_gyro_needs_it_fitted_and_a_bad_action_is_refused():
    settings = EnvSettings()
    params = robot_params(settings, None)
    policy = policy_controller(lambda obs: np.zeros(10), settings)(params, TRIALS.start_delay)
    assert policy.reads() == {"gyro": "vg941-3d"}
    with pytest.raises(InputError, match="reads the vg941-3d gyro, which run 0 does not fit"):
        Simulation(params).run(policy, 0.01)
    other = policy_controller(lambda obs: np.zeros(10), EnvSettings(gyro="enc-03j"))(params, TRIALS.start_delay)
    assert fitted_sensors(other)["gyro"].slug == "enc-03j"                 # the trials fit the gyro it observes
    assert PerRobot([policy, PronkController(params)]).reads() == {"gyro": "vg941-3d"}    # a batch: what any reads
    with pytest.raises(ValueError, match="different gyros: vg941-3d and enc-03j"):
        PerRobot([policy, other]).reads()
    with pytest.raises(ValueError, match="10 finite numbers"):
        timed_runs(params, [0], TRIALS, policy_controller(lambda obs: np.zeros(6), settings))
