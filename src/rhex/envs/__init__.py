"""Gymnasium environments of RHex pronking (§4.5-4.9): ``import rhex.envs`` registers ``rhex/Pronk-v0`` (the
sagittal model) and ``rhex/Pronk3D-v0`` (3D), each with its vector environment on the batch runner.

    import gymnasium as gym
    import rhex.envs

    env = gym.make("rhex/Pronk-v0")                                   # one stride per step, Table 7 underneath
    envs = gym.make_vec("rhex/Pronk-v0", num_envs=8, vectorization_mode="vector_entry_point")

:class:`PronkEnv` documents the actions, observations, rewards and arguments. MuJoCo picks its OpenGL platform
once, when first imported: on Linux this sets ``MUJOCO_GL=egl`` (if unset) first, for ``render_mode="rgb_array"``
without a display.
"""

import os
import sys

if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")     # headless: MuJoCo's EGL context, not a window

from gymnasium.envs.registration import register, registry  # noqa: E402

from rhex.envs.pronk import PronkEnv, PronkVectorEnv  # noqa: E402
from rhex.envs.settings import EnvSettings, GaitResidual  # noqa: E402

MAX_EPISODE_STEPS = 100     # strides (gait mode, about 22 s); duty mode: give max_episode_steps to gym.make
ENVIRONMENTS = {"rhex/Pronk-v0": "sagittal", "rhex/Pronk3D-v0": "3d"}

for _id, _model in ENVIRONMENTS.items():
    if _id not in registry:
        register(id=_id, entry_point="rhex.envs.pronk:PronkEnv", vector_entry_point="rhex.envs.pronk:PronkVectorEnv",
                 max_episode_steps=MAX_EPISODE_STEPS, kwargs={"model": _model})

__all__ = ["ENVIRONMENTS", "MAX_EPISODE_STEPS", "EnvSettings", "GaitResidual", "PronkEnv", "PronkVectorEnv"]
