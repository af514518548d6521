"""A short Stable-Baselines3 SAC run on dpbench's pendubot environment with the training environment's
arguments (docs/python.md, "Gymnasium"); not part of CI (torch is large). Prints the mean return of
deterministic evaluation episodes before and after training.

    python python/benches/sb3_sac.py [--steps 20000] [--seed 0]
"""

import argparse
import time

import gymnasium as gym
import numpy as np
from stable_baselines3 import SAC

import dpbench  # noqa: F401

TRAINING = dict(dt=0.01, torque_limit=5.0, episode_steps=500, frictionless=True, start_noise=[0.01, 0.05])


def evaluate(model, episodes, seed):
    env = gym.make("dpbench/Pendubot-v0", **TRAINING)
    returns, heights = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        total, done, top = 0.0, False, -np.inf
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = env.step(action)
            total += r
            top = max(top, -0.3 * np.cos(obs[0]) - 0.2 * np.cos(obs[0] + obs[1]))  # the pendubot's links
            done = term or trunc
        returns.append(total)
        heights.append(top)
    return float(np.mean(returns)), float(np.mean(heights))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    env = gym.make("dpbench/Pendubot-v0", **TRAINING)
    model = SAC("MlpPolicy", env, policy_kwargs=dict(net_arch=[64, 64]), learning_rate=1e-3, seed=a.seed, verbose=0)
    before = evaluate(model, 4, 1000)
    start = time.time()
    model.learn(total_timesteps=a.steps)
    secs = time.time() - start
    after = evaluate(model, 4, 1000)
    print(f"SAC on dpbench/Pendubot-v0 (training arguments), {a.steps} steps in {secs:.0f} s ({a.steps / secs:.0f} steps/s)")
    print(f"evaluation (4 episodes of 5 s): mean return {before[0]:.0f} -> {after[0]:.0f}, "
          f"mean highest end-effector height {before[1]:.3f} m -> {after[1]:.3f} m (upright: 0.5 m)")


if __name__ == "__main__":
    main()
