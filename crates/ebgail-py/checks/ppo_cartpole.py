"""Stable-Baselines3's PPO with its default settings learns our cart-pole.

Passes when the mean return of 10 deterministic evaluation episodes (reset seeds 1000..1009)
is at least 95% of the committed expert's mean return (experts/cartpole/meta.json).
Usage: python ppo_cartpole.py [BUDGET_STEPS] [SEED]
"""

import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO

import ebgail_rs
from ebgail_rs import _core

budget = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 0
torch.set_num_threads(1)

expert = json.loads((Path(_core.default_experts_dir()) / "cartpole" / "meta.json").read_text())
expert_mean = expert["expert"]["mean"]

env = gym.make("ebgail_rs/CartPole-v1")
model = PPO("MlpPolicy", env, seed=seed, verbose=0)
started = time.time()
model.learn(total_timesteps=budget)
seconds = time.time() - started

returns, lengths = [], []
eval_env = ebgail_rs.make("cartpole")
for episode in range(10):
    obs, _ = eval_env.reset(seed=1000 + episode)
    total, steps, done = 0.0, 0, False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = eval_env.step(action)
        total += reward
        steps += 1
        done = terminated or truncated
    returns.append(total)
    lengths.append(steps)

mean = float(np.mean(returns))
ratio = mean / expert_mean
print(
    f"PPO (SB3 defaults, seed {seed}) on ebgail_rs/CartPole-v1: {budget} steps in {seconds:.0f} s; "
    f"mean return over 10 episodes {mean:.1f} (lengths {min(lengths)}-{max(lengths)}), "
    f"expert {expert_mean:.1f}: {ratio:.3f} of the expert"
)
if ratio < 0.95:
    raise SystemExit(f"PPO reached {ratio:.3f} of the expert's return, below 0.95")
