"""Control steps per second of one core: our rapier tasks against MuJoCo's models of the same
robots, measured side by side in one sitting, rounds interleaved so that both see the same load.

Ours: `envs/locomotion/examples/step_profile.rs` on rapier and `envs/mujoco/examples/mujoco_step_profile.rs`
on our MuJoCo backend (the same task through the project's `Env`: uniform-random actions, reset at
termination or after 1,000 steps). Theirs: MuJoCo's `mj_step` from Python on Gymnasium v5's model, `frame_skip`
substeps per control step, uniform-random controls in the actuators' range drawn beforehand,
reset every 1,000 steps (no termination: pure physics); and Gymnasium's own `env.step`
(observation, reward and termination included, reset where an episode ends).

Run through `scripts/physics-vs-mujoco.sh`, which builds the examples and the virtual environment.

    python scripts/physics-vs-mujoco.py STEP_PROFILE MUJOCO_STEP_PROFILE [--steps N] [--rounds R] [--tasks a,b]
"""

import argparse
import re
import statistics
import subprocess
import time

import gymnasium
import mujoco
import numpy as np

# Our task name -> Gymnasium's id of the same robot (Simple Humanoid is rllab's, not in Gymnasium).
GYMNASIUM = {
    "swimmer": "Swimmer-v5",
    "hopper": "Hopper-v5",
    "walker": "Walker2d-v5",
    "half-cheetah": "HalfCheetah-v5",
    "ant": "Ant-v5",
    "humanoid": "Humanoid-v5",
}


def ours(binary: str, task: str, steps: int) -> float:
    out = subprocess.run([binary, task, str(steps)], check=True, capture_output=True, text=True)
    rate = re.search(r"([0-9.]+) steps/s", out.stdout)
    if rate is None:
        raise SystemExit(f"{binary}: no rate in its output {out.stdout!r}")
    return float(rate.group(1))


def mj_step_rate(env_id: str, steps: int, seed: int) -> float:
    env = gymnasium.make(env_id)
    model, skip = env.unwrapped.model, env.unwrapped.frame_skip
    data = mujoco.MjData(model)
    lo, hi = model.actuator_ctrlrange.T
    ctrl = np.random.default_rng(seed).uniform(lo, hi, size=(steps, model.nu))
    started = time.perf_counter()
    for i in range(steps):
        data.ctrl[:] = ctrl[i]
        mujoco.mj_step(model, data, nstep=skip)
        if (i + 1) % 1000 == 0:
            mujoco.mj_resetData(model, data)
    rate = steps / (time.perf_counter() - started)
    env.close()
    return rate


def gymnasium_rate(env_id: str, steps: int, seed: int) -> float:
    env = gymnasium.make(env_id)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    started = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - started)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("step_profile", help="the built step_profile example of envs-locomotion")
    parser.add_argument("mujoco_step_profile", help="the built step_profile example of envs-mujoco")
    parser.add_argument("--steps", type=int, default=10_000, help="control steps per measurement")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds per task")
    parser.add_argument("--tasks", default=",".join(GYMNASIUM), help="comma-separated task names")
    args = parser.parse_args()
    tasks = args.tasks.split(",")
    for task in tasks:
        if task not in GYMNASIUM:
            raise SystemExit(f"--tasks: no MuJoCo counterpart for `{task}`; choose from {', '.join(GYMNASIUM)}")
    print(f"mujoco {mujoco.__version__}, gymnasium {gymnasium.__version__}; {args.steps} control steps, "
          f"median of {args.rounds} interleaved rounds")
    print("| task | ours (rapier) | MuJoCo `mj_step` | ours / MuJoCo | ours on MuJoCo (`-mujoco`) | Gymnasium `step` |")
    print("|---|---|---|---|---|---|")
    for task in tasks:
        rates = {"ours": [], "ours_mj": [], "mj": [], "gym": []}
        for r in range(args.rounds):
            # Alternate who goes first so that neither always runs on a warmer machine.
            order = ["ours", "ours_mj", "mj", "gym"]
            for who in order if r % 2 == 0 else order[::-1]:
                if who == "ours":
                    rates[who].append(ours(args.step_profile, task, args.steps))
                elif who == "ours_mj":
                    rates[who].append(ours(args.mujoco_step_profile, f"{task}-mujoco", args.steps))
                elif who == "mj":
                    rates[who].append(mj_step_rate(GYMNASIUM[task], args.steps, r))
                else:
                    rates[who].append(gymnasium_rate(GYMNASIUM[task], args.steps, r))
        med = {k: statistics.median(v) for k, v in rates.items()}
        print(f"| {task} | {med['ours'] / 1e3:.1f}k | {med['mj'] / 1e3:.1f}k | "
              f"{med['ours'] / med['mj']:.2f}x | {med['ours_mj'] / 1e3:.1f}k | "
              f"{med['gym'] / 1e3:.1f}k |", flush=True)


if __name__ == "__main__":
    main()
