"""Records what Gymnasium's own MuJoCo tasks do from given states under given controls, as the
data `envs/mujoco/tests/gymnasium_parity.rs` replays against our MuJoCo tasks (a test that
needs MuJoCo but no Python).

For each task: episodes that start from `env.reset(seed=k)` (the state it draws is recorded)
and step under pseudo-random actions in [-1, 1] (`action`: integers only, so the Rust test makes
the same float32 values without storing them; mapped onto the control range as our tasks map
them, `mid + half * action` in double precision) until termination or the step count.
Per step it records the reward and termination exactly (a float's `repr` round-trips) and a
64-bit FNV-1a hash of the observation's float64 bits; the first steps' observations are also
kept in full (first episode), so that a failure shows the values. Run through `scripts/mujoco-parity.sh`, which
makes the pinned virtual environment.

    python scripts/mujoco-parity.py OUT.json [--steps 300] [--seed 0]
"""

import argparse
import json
import struct

import gymnasium
import mujoco
import numpy as np

# Our task name -> Gymnasium's id.
TASKS = {
    "swimmer-mujoco": "Swimmer-v5",
    "hopper-mujoco": "Hopper-v5",
    "walker-mujoco": "Walker2d-v5",
    "half-cheetah-mujoco": "HalfCheetah-v5",
    "ant-mujoco": "Ant-v5",
    "humanoid-mujoco": "Humanoid-v5",
}
FULL_OBSERVATIONS = 3


MASK = 0xFFFFFFFFFFFFFFFF


def splitmix64(x: int) -> int:
    z = (x + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def action(seed: int, step: int, component: int) -> np.float32:
    """Component `component` of the `step`-th action: 24 random bits of SplitMix64 scaled
    exactly onto [-1, 1) in float32."""
    bits = splitmix64((seed << 40) ^ (step << 8) ^ component) >> 40
    return np.float32(bits) / np.float32(1 << 23) - np.float32(1.0)


def fnv(values: np.ndarray) -> str:
    """FNV-1a over the little-endian bytes of float64 values, as envs_core::Fnv hashes bytes."""
    h = 0xCBF29CE484222325
    for b in struct.pack(f"<{len(values)}d", *values):
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def record(task: str, env_id: str, steps: int, seed: int) -> dict:
    env = gymnasium.make(env_id).unwrapped
    lo, hi = env.model.actuator_ctrlrange.T
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    episodes, taken, k = [], 0, 0
    while taken < steps:
        obs, _ = env.reset(seed=seed + k)
        episode = {
            "qpos": env.data.qpos.tolist(),
            "qvel": env.data.qvel.tolist(),
            "first_observation_hash": fnv(obs),
            "first_observation": obs.tolist() if k == 0 else [],
            "rewards": [],
            "terminated": [],
            "observation_hashes": [],
            "observations": [],
        }
        while taken < steps:
            a = np.array([action(seed, taken, j) for j in range(env.model.nu)], np.float32)
            ctrl = mid + half * a.astype(np.float64)
            obs, reward, terminated, _, _ = env.step(ctrl)
            taken += 1
            episode["rewards"].append(float(reward))
            episode["terminated"].append(bool(terminated))
            episode["observation_hashes"].append(fnv(obs))
            if k == 0 and len(episode["observations"]) < FULL_OBSERVATIONS:
                episode["observations"].append(obs.tolist())
            if terminated:
                break
        episodes.append(episode)
        k += 1
    return {"gymnasium_id": env_id, "episodes": episodes}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("out")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    data = {
        "mujoco": mujoco.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "steps": args.steps,
        "seed": args.seed,
        "tasks": {t: record(t, g, args.steps, args.seed) for t, g in TASKS.items()},
    }
    with open(args.out, "w") as f:
        json.dump(data, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
