"""The Gymnasium environments: the API checker, determinism, the vector env against single ones, episode ends,
rewards, arguments and rendering."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rhex.envs
from rhex.envs import PronkEnv, PronkVectorEnv
from rhex.errors import InputError

# check_env's advice this environment does not follow: the gait residual's box is in SI units (documented), and
# encoder angles, speeds, currents and rates have no bound.
EXPECTED_ADVICE = ("symmetric and normalized space", "minimum value is -infinity", "maximum value is infinity")


def make(env_id="rhex/Pronk-v0", **kwargs):
    return gym.make(env_id, disable_env_checker=True, **kwargs)


def rollout(env, actions, seed):
    """Observations, rewards and infos of ``actions`` from ``reset(seed=seed)``."""
    obs, _ = env.reset(seed=seed)
    out = [(obs, 0.0, {})]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, reward, info))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("env_id, kwargs", [("rhex/Pronk-v0", {}), ("rhex/Pronk3D-v0", {}),
                                            ("rhex/Pronk-v0", {"action_mode": "duty", "privileged": True}),
                                            ("rhex/Pronk-v0", {"controller": "closed-loop"})],
                         ids=["sagittal-gait", "3d-gait", "sagittal-duty", "sagittal-closed-loop"])
def test_the_gymnasium_checker_passes_render_included(env_id, kwargs):
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)           # its render check makes the spec's env with render_mode="rgb_array"
    advice = [str(w.message) for w in caught]
    assert all(any(known in text for known in EXPECTED_ADVICE) for text in advice), advice
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (320, 480, 3) and frame.dtype == np.uint8 and frame.std() > 10
    env.close()


def test_registration():
    for env_id, model in rhex.envs.ENVIRONMENTS.items():
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == rhex.envs.MAX_EPISODE_STEPS and spec.kwargs == {"model": model}
    envs = gym.make_vec("rhex/Pronk3D-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, PronkVectorEnv) and envs.unwrapped.max_episode_steps == 100
    assert envs.unwrapped.params.leg.compliance_angle == 0.6 and envs.observation_space.shape == (2, 34)
    envs.close()


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    env = make()
    actions = [np.full(10, 0.02, dtype=np.float32)] * 3
    first, again, other = rollout(env, actions, 4), rollout(env, actions, 4), rollout(env, actions, 5)
    for a, b in zip(first, again):
        assert np.array_equal(a[0], b[0]) and a[1] == b[1] and a[2] == b[2]
    assert not np.array_equal(first[-1][0], other[-1][0])


@pytest.mark.parametrize("env_id, mode, steps", [("rhex/Pronk-v0", "gait", 5), ("rhex/Pronk3D-v0", "duty", 25)])
def test_the_vector_env_is_n_single_envs_to_the_bit(env_id, mode, steps):
    """Three robots in one batch against three environments, random actions, seeds 10, 11, 12, through their
    time limits and the next-step autoreset that follows."""
    limit = 3 if mode == "gait" else 10
    vector = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", action_mode=mode,
                          max_episode_steps=limit)
    singles = [make(env_id, action_mode=mode, max_episode_steps=limit) for _ in range(3)]
    observations, _ = vector.reset(seed=10)
    assert np.array_equal(observations, np.stack([env.reset(seed=10 + i)[0] for i, env in enumerate(singles)]))
    rng = np.random.default_rng(0)
    ended, resets = [False] * 3, 0
    for _ in range(steps):
        actions = (rng.uniform(-1, 1, vector.action_space.shape) * vector.single_action_space.high).astype(np.float32)
        observations, rewards, terminations, truncations, infos = vector.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                (obs, _), reward, terminated, truncated = env.reset(), 0.0, False, False
                resets += 1
            else:
                obs, reward, terminated, truncated, info = env.step(actions[i])
                assert info["x_position"] == infos["x_position"][i] and info["failure"] == infos["failure"][i]
            assert np.array_equal(obs, observations[i]) and reward == rewards[i]
            assert (terminated, truncated) == (terminations[i], truncations[i])
            ended[i] = terminated or truncated
    assert resets >= 3
    vector.close()


def test_a_gait_step_is_a_stride_and_its_rewards_add_up():
    env = make(forward_weight=2.0, energy_weight=0.01, survive_weight=0.5, target_speed=0.5)
    obs, info = env.reset(seed=1)
    assert info["time_s"] == pytest.approx(0.2 + 0.4 + 0.13, abs=0.002)     # standing, crouch, first stance
    energy = env.unwrapped._robots.stepper.battery_energy
    for _ in range(4):
        before = float(energy[0])
        obs, reward, terminated, truncated, info = env.step(np.zeros(10, dtype=np.float32))
        dt, dx = info["step_time_s"], info["x_velocity"] * info["step_time_s"]
        assert 0.15 < dt < 1.0 and not terminated and info["failure"] == ""     # start-up strides stumble: longer
        assert info["energy_j"] == pytest.approx(float(energy[0]) - before)
        assert info["reward_energy"] == pytest.approx(-0.01 * info["energy_j"])
        assert info["reward_forward"] == pytest.approx(2.0 * (0.5 * dt - abs(dx - 0.5 * dt)))
        assert info["reward_survive"] == pytest.approx(0.5 * dt)
        assert reward == pytest.approx(info["reward_forward"] + info["reward_energy"] + info["reward_survive"])
    names = env.unwrapped.observation_names
    front = [names.index(f"leg{i}_encoder_angle_rad") for i in (1, 2, 4, 5)]
    assert np.all(obs[front] > 0.2)                # a stride ends at the front legs' liftoff, swept back past 11 deg


def test_a_residual_changes_the_gait_it_names():
    env = make()
    env.reset(seed=2)
    action = np.zeros(10, dtype=np.float32)
    action[0] = math.radians(4)                    # the front legs land at 22 deg instead of 18
    action[5] = -1.0                               # beyond the back group's limit: clipped to -5 deg
    env.step(action)
    gait = env.unwrapped._robots.pronk.rows["gait"][0]
    assert gait[0, 0] == pytest.approx(math.radians(22)) and gait[1, 0] == pytest.approx(math.radians(10))


@pytest.mark.parametrize("kwargs, why", [
    ({"action_mode": "duty"}, "the body hit the ground"),                        # zero duties: it folds its legs
    ({"action_mode": "duty", "terrain": "rough:1"}, "the body hit the ground"),
    ({"max_tilt": math.radians(2)}, "flip: body tilted past 2 deg"),
    ({"stride_timeout": 0.05}, "stalled: no liftoff of the front legs in 0.05 s")])
def test_falls_and_stalls_end_the_episode(kwargs, why):
    env = make(max_episode_steps=500, **kwargs)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(500):
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated:
            break
    assert terminated and not truncated and info["failure"] == why and info["reward_survive"] == 0.0
    again = env.step(action)                       # an ended episode stays ended, and takes no time
    assert again[2] and again[4]["failure"] == why and again[4]["step_time_s"] == 0.0


def test_a_time_limit_truncates():
    env = make(max_episode_steps=2)
    env.reset(seed=0)
    assert not env.step(np.zeros(10))[3] and env.step(np.zeros(10))[3]


def test_pushes_terrain_surface_and_legs_are_the_environments():
    params = make(surface="tile", terrain="step:2@3", legs="radial").unwrapped.params
    assert (params.ground.surface, params.ground.terrain, params.leg.compliance_angle) == ("tile", "step:2@3", 0.0)
    shoved, calm = (rollout(make(**kwargs), [np.zeros(10)] * 8, 3) for kwargs in ({"pushes": ("3@2.0",)}, {}))
    before = [k for k, (_, _, info) in enumerate(calm) if info.get("time_s", 0.0) < 2.0]
    assert all(np.array_equal(shoved[k][0], calm[k][0]) for k in before)      # the same episode until the push
    assert len(before) < 8 and not np.array_equal(shoved[-1][0], calm[-1][0])   # and another from then on


def test_the_observation_is_the_robot_computers_and_privileged_adds_the_true_state():
    env = make(privileged=True, gyro=None)
    obs, _ = env.reset(seed=0)
    names = env.unwrapped.observation_names
    assert len(names) == obs.shape[0] == 31 + 6 and "gyro_y_radps" not in names
    stepper = env.unwrapped._robots.stepper
    assert np.array_equal(obs[names.index("x_m"):], np.r_[stepper.qpos[0, :3], stepper.qvel[0, :3]])
    sensors = stepper.sensors
    assert np.array_equal(obs[:6], sensors.leg_angle[0]) and obs[names.index("measured_bus_voltage_v")] > 20
    three = make("rhex/Pronk3D-v0", privileged=True)
    obs3, _ = three.reset(seed=0)
    assert len(three.unwrapped.observation_names) == obs3.shape[0] == 34 + 13


def test_standing_toes_are_drawn_green():
    env = make(action_mode="duty", render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    frame = env.render().astype(int)
    green = (frame[..., 1] > frame[..., 0] + 40) & (frame[..., 1] > frame[..., 2] + 40)
    assert frame.shape == (240, 320, 3) and green.sum() > 10
    env.close()


@pytest.mark.parametrize("kwargs, words", [
    ({"action_mode": "torque"}, ["action_mode", "gait, duty"]),
    ({"control_rate": 300.0}, ["control_rate", "300 Hz", "divide"]),
    ({"target_speed": -1.0}, ["target_speed", ">= 0"]),
    ({"terrain": "hill"}, ["terrain", "slope:DEG"]),
    ({"surface": "ice"}, ["surface", "linoleum"]),
    ({"legs": "wheels"}, ["legs", "four-bar"]),
    ({"pushes": ("2@random",)}, ["pushes", "@random"]),
    ({"pushes": ("2@1:y",)}, ["pushes", "3D model"]),
    ({"pushes": "2@1"}, ["pushes", "list"]),
    ({"gyro": "vg941"}, ["gyro", "vg941-3d"]),
    ({"max_tilt": 4.0}, ["max_tilt", "3.14159"]),
    ({"render_mode": "human"}, ["render_mode", "rgb_array"]),
    ({"width": 4000}, ["width", "1280"]),
    ({"residual": rhex.envs.GaitResidual(speed_2=math.radians(200))}, ["speed_2", "residual", "allowed"]),
    ({"params": {"leg.stiffness": 2000}}, ["params", "RobotParams"]),
])
def test_a_bad_argument_gets_one_clear_error(kwargs, words):
    with pytest.raises(InputError) as error:
        PronkEnv(**kwargs)
    assert all(w in str(error.value) for w in words), str(error.value)


def test_a_bad_vector_argument_gets_one_clear_error():
    with pytest.raises(InputError, match="num_envs"):
        PronkVectorEnv(0)
    with pytest.raises(InputError, match="unknown argument 'speed'"):
        PronkVectorEnv(2, speed=1.0)
