"""HumanCompatibleAI `imitation`'s BC, trained on our cart-pole demonstrations through the
optional import (Demonstrations.to_imitation), balances the pole.

Passes when all 10 deterministic evaluation episodes (reset seeds 1000..1009) run to the
horizon (500 steps) without the pole falling. Usage: python imitation_bc.py [TRAJECTORIES]
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch
from imitation.algorithms import bc
from imitation.data import rollout

import ebgail_rs
from ebgail_rs import _core

trajectories = int(sys.argv[1]) if len(sys.argv) > 1 else 10
torch.set_num_threads(1)
torch.manual_seed(0)

demos = ebgail_rs.demonstrations("cartpole", trajectories=trajectories)
transitions = rollout.flatten_trajectories(demos.to_imitation())
env = ebgail_rs.make("cartpole")
trainer = bc.BC(
    observation_space=env.observation_space,
    action_space=env.action_space,
    demonstrations=transitions,
    rng=np.random.default_rng(0),
)
trainer.train(n_epochs=10, progress_bar=False)

expert = json.loads((Path(_core.default_experts_dir()) / "cartpole" / "meta.json").read_text())
returns, lengths, fell = [], [], 0
for episode in range(10):
    obs, _ = env.reset(seed=1000 + episode)
    total, steps, done = 0.0, 0, False
    while not done:
        action, _ = trainer.policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        steps += 1
        done = terminated or truncated
    fell += int(terminated)
    returns.append(total)
    lengths.append(steps)
mean = float(np.mean(returns))
print(
    f"imitation BC on {len(demos)} cart-pole demonstrations ({len(transitions)} transitions): "
    f"episode lengths {min(lengths)}-{max(lengths)}, {fell} of 10 fell; mean return {mean:.1f}, "
    f"expert {expert['expert']['mean']:.1f} ({mean / expert['expert']['mean']:.3f})"
)
if fell or min(lengths) < env.horizon:
    raise SystemExit("BC's policy did not balance the pole in every episode")
