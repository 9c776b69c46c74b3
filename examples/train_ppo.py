"""Learn a gait residual on ``rhex/Pronk-v0`` with PPO, then time the learned pronk in the speed trials (§4.6-4.7).

The agent sets both leg groups' Table 7 values once per stride (gait mode: a residual on the Table 7 gait, the
pronk of Fig. 39 underneath at 1 kHz) and is trained with Stable-Baselines3's PPO (MlpPolicy, on the CPU,
seeded), its actions scaled to [-1, 1] and its observations normalised (VecNormalize). The learned policy
(deterministic) then runs the seeded speed trials, as :class:`rhex.envs.policy.PolicyPronk`, beside Table 7's
pronk, on linoleum, tile and carpet, both with the environment's gyro fitted (the policy observes it).

Install (a CPU build of torch first keeps pip from fetching a CUDA one)::

    pip install torch --index-url https://download.pytorch.org/whl/cpu
    pip install '.[learn]'

Run::

    python3 examples/train_ppo.py --timesteps 60000 --out runs/ppo

Budget: a stride costs some 15-40 ms of one core, so the default 60000 strides train in well under an hour on
two cores; the README gives the run measured.

Writes to ``--out``: ``returns.csv`` and ``returns.png`` (each training episode's return, with the
zero-residual Table 7 return beside it), ``policy.zip`` and ``vecnormalize.pkl`` (the model and its
observation statistics), ``evaluation.json`` (the speed trials, and the returns of Table 7 and of the learned
policy over the same seeded episodes) and ``run.json`` (the arguments, hyperparameters, versions, wall times).
"""

from __future__ import annotations

import argparse
import csv
import platform
import time
from importlib.metadata import version
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
import torch
from gymnasium.wrappers import RescaleAction
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

import rhex.envs  # noqa: F401  (registers rhex/Pronk-v0)
from rhex.control.pronk import PronkController
from rhex.envs.core import robot_params
from rhex.envs.policy import policy_controller
from rhex.experiments.speed_trials import TrialSettings, timed_runs, trial_statistics
from rhex.jsonable import dumps_json
from rhex.tables import format_table

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ENV_ID = "rhex/Pronk-v0"
SURFACES = ("linoleum", "tile", "carpet")
EPISODES = 8                  # seeded episodes each for the Table 7 and the learned policy's returns
EPISODE_SEED = 10_000         # their first seed, apart from training's
PPO_SETTINGS = {"n_steps": 256, "batch_size": 128, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.99,
                "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0}
POLICY_KWARGS = {"log_std_init": -1.0}        # exploration 0.37 of each residual's limit at first


def make_env() -> gym.Env:
    """One training environment (``rhex.envs:`` registers it in a worker process): the residual scaled to [-1, 1]."""
    return RescaleAction(gym.make(f"rhex.envs:{ENV_ID}"), np.float32(-1.0), np.float32(1.0))


class Returns(BaseCallback):
    """Each finished training episode's (timesteps, return, length, wall s), from the Monitor's infos."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[dict] = []
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                self.rows.append({"timesteps": self.num_timesteps, "return": info["episode"]["r"],
                                  "length": info["episode"]["l"], "wall_s": time.perf_counter() - self.start})
        return True


def learned_policy(model: PPO, normalize: VecNormalize):
    """The trained model as a policy of the environment's units: observation -> the residual (SI)."""
    scale = make_env()                      # the wrapper's own map from [-1, 1] to the residual's box

    def policy(observation: np.ndarray) -> np.ndarray:
        action, _ = model.predict(normalize.normalize_obs(observation), deterministic=True)
        return scale.action(action)

    return policy


def episode_returns(policy, episodes: int = EPISODES, seed: int = EPISODE_SEED) -> list[float]:
    """Returns of whole ``rhex/Pronk-v0`` episodes seeded ``seed``, ``seed + 1``, ... (robot i of one vector env)."""
    envs = gym.make_vec(ENV_ID, num_envs=episodes, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=seed)
    total, done = np.zeros(episodes), np.zeros(episodes, dtype=bool)
    while not done.all():
        obs, reward, terminated, truncated, _ = envs.step(np.stack([policy(o) for o in obs]))
        total += np.where(done, 0.0, reward)
        done |= terminated | truncated
    envs.close()
    return total.tolist()


def train(args: argparse.Namespace) -> tuple[PPO, VecNormalize, list[dict]]:
    venv = make_vec_env(make_env, n_envs=args.n_envs, seed=args.seed, vec_env_cls=SubprocVecEnv)
    normalize = VecNormalize(venv, gamma=PPO_SETTINGS["gamma"])         # make_vec_env's Monitor logs raw returns
    model = PPO("MlpPolicy", normalize, seed=args.seed, device="cpu", policy_kwargs=POLICY_KWARGS, verbose=0,
                **PPO_SETTINGS)
    returns = Returns()
    model.learn(total_timesteps=args.timesteps, callback=returns)
    normalize.training = False
    normalize.close()
    return model, normalize, returns.rows


def speed_trials(policy, runs: int) -> list[dict]:
    """The seeded speed trials (§4.6) of the learned policy and of Table 7 on each floor, both with the gyro fitted."""
    settings = gym.make(ENV_ID).unwrapped.settings
    trials = TrialSettings(runs=runs)
    rows = []
    for surface in SURFACES:
        params = robot_params(settings.with_changes({"surface": surface}), None)
        for name, make in (("learned", policy_controller(policy, settings)),
                           ("table7", lambda p, start: PronkController(p, start_time=start))):
            results = timed_runs(params, range(runs), trials, make)      # fitting the sensors each controller reads
            stats = trial_statistics([r.row for r in results])
            timed = stats["all_timed_runs"]
            rows.append({"surface": surface, "controller": name, "runs": runs, "successes": stats["successes"],
                         "speed_mps": stats["speed_mps"]["mean"], "power_w": stats["power_w"]["mean"],
                         "specific_resistance": stats["specific_resistance"]["mean"], "timed_runs": timed["runs"],
                         "timed_speed_mps": timed["speed_mps"]["mean"],
                         "timed_specific_resistance": timed["specific_resistance"]["mean"],
                         "failures": sorted({r.failure_kind for r in results if r.failure_kind}),
                         "statistics": stats})
    return rows


def plot(rows: list[dict], table7: list[float], learned: list[float], path: Path) -> None:
    t = np.array([r["timesteps"] for r in rows])
    r = np.array([r["return"] for r in rows])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, r, ".", color="0.7", ms=3, label="training episode (stochastic policy)")
    window = max(1, len(r) // 20)
    if len(r) >= window:
        ax.plot(t[window - 1:], np.convolve(r, np.ones(window) / window, "valid"), color="C0",
                label=f"mean of {window} episodes")
    ax.axhline(np.mean(table7), color="C3", ls="--", label=f"Table 7, zero residual ({np.mean(table7):.1f})")
    ax.axhline(np.mean(learned), color="C2", ls=":", label=f"learned, deterministic ({np.mean(learned):.1f})")
    ax.set(xlabel="timesteps (strides)", ylabel="episode return", title=f"PPO on {ENV_ID} (gait residual)")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--timesteps", type=int, default=60_000, help="PPO's environment steps (strides)")
    parser.add_argument("--seed", type=int, default=0, help="seeds PPO, its networks and the training episodes")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo"), help="the output folder")
    parser.add_argument("--runs", type=int, default=25, help="speed-trial runs per floor and controller")
    parser.add_argument("--n-envs", type=int, default=4, help="training environments, one process each")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)                 # the environments' processes have the other cores

    start = time.perf_counter()
    model, normalize, rows = train(args)
    training_s = time.perf_counter() - start
    model.save(args.out / "policy.zip")
    normalize.save(args.out / "vecnormalize.pkl")
    with open(args.out / "returns.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["timesteps", "return", "length", "wall_s"])
        writer.writeheader()
        writer.writerows(rows)

    start = time.perf_counter()
    policy = learned_policy(model, normalize)
    table7 = episode_returns(lambda obs: np.zeros(10, dtype=np.float32))
    learned = episode_returns(policy)
    plot(rows, table7, learned, args.out / "returns.png")
    trials = speed_trials(policy, args.runs)
    evaluation_s = time.perf_counter() - start

    columns = ["surface", "controller", "successes", "runs", "speed_mps", "power_w", "specific_resistance",
               "timed_runs", "timed_speed_mps", "timed_specific_resistance"]
    print(format_table(trials, columns, title="Speed trials (speed, power, ε: successful runs; timed_: every run "
                                              "that reached the second line)"))
    print(f"episode return over {EPISODES} seeded episodes: Table 7 {np.mean(table7):.2f}, "
          f"learned {np.mean(learned):.2f}; training {training_s / 60:.1f} min, evaluation {evaluation_s / 60:.1f} min")
    (args.out / "evaluation.json").write_text(dumps_json({
        "speed_trials": trials, "episode_returns": {"seeds_from": EPISODE_SEED, "table7": table7, "learned": learned},
        "trial_seed": 0}))
    (args.out / "run.json").write_text(dumps_json({
        "arguments": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "env_id": ENV_ID, "ppo": PPO_SETTINGS, "policy_kwargs": POLICY_KWARGS, "vec_normalize": "observations "
        "and rewards", "episodes": len(rows), "training_s": training_s, "evaluation_s": evaluation_s,
        "versions": {name: version(name) for name in ("rhex", "stable-baselines3", "torch", "gymnasium", "numpy",
                                                      "mujoco")} | {"python": platform.python_version()},
        "torch_threads": torch.get_num_threads()}))


if __name__ == "__main__":
    main()
