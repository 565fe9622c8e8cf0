"""Steps per second from Python: ebgail_rs's Hopper against Gymnasium's MuJoCo Hopper-v5, in
one process, interleaved round by round so that both sides see the same machine load.

  taskset -c 0 python speed.py single   # one env, pinned to one core
  python speed.py vector                # 16 copies: SyncVectorEnv of Hopper-v5 against
                                        # ebgail_rs.make_vec("hopper", 16) on 2 Rust threads

Each round times every contender for STEPS steps (resetting where an episode ends, as a
training loop does) with actions drawn beforehand; the table gives each contender's median
over the rounds and the ratios of the medians.
"""

import statistics
import sys
import time

import gymnasium as gym
import numpy as np

import ebgail_rs

mode = sys.argv[1] if len(sys.argv) > 1 else "single"
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 7


def single_rate(env, steps):
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 3)).astype(np.float32)
    env.reset(seed=0)
    started = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - started)


def vector_rate(envs, steps):
    n = envs.num_envs
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 3)).astype(np.float32)
    envs.reset(seed=0)
    started = time.perf_counter()
    for a in actions:
        envs.step(a)
    return n * steps / (time.perf_counter() - started)


if mode == "single":
    steps = 5000
    contenders = {
        "Gymnasium Hopper-v5, gymnasium.make": (gym.make("Hopper-v5"), single_rate),
        "ebgail_rs Hopper-v1, gymnasium.make": (gym.make("ebgail_rs/Hopper-v1"), single_rate),
        "Gymnasium Hopper-v5, unwrapped": (gym.make("Hopper-v5").unwrapped, single_rate),
        "ebgail_rs.make('hopper')": (ebgail_rs.make("hopper"), single_rate),
    }
    pairs = [
        ("ebgail_rs Hopper-v1, gymnasium.make", "Gymnasium Hopper-v5, gymnasium.make"),
        ("ebgail_rs.make('hopper')", "Gymnasium Hopper-v5, unwrapped"),
    ]
elif mode == "vector":
    steps = 300
    n = 16
    contenders = {
        "Gymnasium SyncVectorEnv, 16 x Hopper-v5": (
            gym.make_vec("Hopper-v5", num_envs=n, vectorization_mode="sync"),
            vector_rate,
        ),
        "ebgail_rs make_vec('hopper', 16), 2 threads": (
            ebgail_rs.make_vec("hopper", n, threads=2),
            vector_rate,
        ),
        "ebgail_rs make_vec('hopper', 16), 1 thread": (
            ebgail_rs.make_vec("hopper", n, threads=1),
            vector_rate,
        ),
    }
    pairs = [
        ("ebgail_rs make_vec('hopper', 16), 2 threads", "Gymnasium SyncVectorEnv, 16 x Hopper-v5"),
        ("ebgail_rs make_vec('hopper', 16), 1 thread", "Gymnasium SyncVectorEnv, 16 x Hopper-v5"),
    ]
else:
    raise SystemExit(f"mode {mode!r}: use `single` or `vector`")

rates = {name: [] for name in contenders}
for name, (env, rate) in contenders.items():  # warm-up: first calls, caches
    rate(env, steps // 10)
for r in range(rounds):
    order = list(contenders.items())
    if r % 2:
        order.reverse()
    for name, (env, rate) in order:
        rates[name].append(rate(env, steps))

median = {name: statistics.median(v) for name, v in rates.items()}
print(f"mode {mode}, {rounds} rounds of {steps} steps each, env steps per second (median, min-max):")
print("| contender | steps/s | range |")
print("|---|---|---|")
for name, v in rates.items():
    print(f"| {name} | {median[name]:,.0f} | {min(v):,.0f}-{max(v):,.0f} |")
for ours, theirs in pairs:
    print(f"ratio {ours} / {theirs}: {median[ours] / median[theirs]:.2f}x")
