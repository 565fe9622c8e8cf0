#!/usr/bin/env python3
"""What a run costs, per task and learner, from the run files of a results directory.

    scripts/cost-table.py docs/results/figure2

For every (task, learner) with run files that record `cpu_seconds` and `time_spent` (commit
5c9bd46 on): the runs counted, CPU seconds per million environment steps (mean over runs; BC,
which takes no environment steps, gets CPU seconds per run instead), that against the physics
alone (one core, uniform-random actions, the criterion figures of docs/performance.md's
"Environments"), and the share of each part of a run's wall time: physics, the policy's forward
passes and sampling, reward-model updates, relabelling, the TRPO step (split into the
conjugate-gradient solve and the value fit where the run records `trpo_parts`, commit 9ab4a4c
on) and evaluation. Shares are of wall time because that is what the parts are timed in; on a
machine shared with other work they are the shares of the time the run was scheduled.
"""
import json
import os
import sys
from collections import defaultdict

# Control steps per second of one core, random actions (docs/performance.md, "Environments").
PHYSICS_RATE = {
    "cartpole": 163e3, "cartpole-swingup": 166e3, "mountain-car": 72e3, "acrobot": 176e3,
    "double-pendulum": 122e3, "swimmer": 19.0e3, "hopper": 64.8e3, "walker": 28.1e3,
    "half-cheetah": 11.9e3, "ant": 7.2e3, "simple-humanoid": 22.1e3, "humanoid": 5.9e3,
}
PARTS = ["physics", "policy", "reward_model", "relabel", "trpo", "evaluation"]


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    groups = defaultdict(list)
    for dirpath, _, files in os.walk(sys.argv[1]):
        if os.path.basename(dirpath) != "runs":
            continue
        for name in sorted(files):
            if not name.endswith(".json"):
                continue
            run = json.load(open(os.path.join(dirpath, name)))
            if run.get("cpu_seconds") is None or not run.get("time_spent"):
                continue
            groups[(run["settings"]["task"], run["learner"])].append(run)
    print("| task | learner | runs | CPU s per 1M steps | physics alone | ratio | "
          "physics | policy | reward model | relabel | TRPO (CG, value fit) | evaluation |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    order = list(PHYSICS_RATE)
    for (task, learner), runs in sorted(
        groups.items(), key=lambda kv: (order.index(kv[0][0]) if kv[0][0] in order else 99, kv[0])
    ):
        steps = sum(r["env_steps"] for r in runs)
        cpu = sum(r["cpu_seconds"] for r in runs)
        wall = sum(r["wall_seconds"] for r in runs)
        share = {p: sum(r["time_spent"].get(p, 0.0) for r in runs) / wall for p in PARTS}
        # Runs before commit 9ab4a4c carry the split as zeros (the field's default).
        parted = [
            r for r in runs if r["time_spent"].get("trpo_parts", {}).get("natural_gradient", 0) > 0
        ]
        if parted:
            pw = sum(r["wall_seconds"] for r in parted)
            cg = sum(r["time_spent"]["trpo_parts"]["natural_gradient"] for r in parted) / pw
            vf = sum(r["time_spent"]["trpo_parts"]["value_fit"] for r in parted) / pw
            trpo = f"{share['trpo']:.0%} ({cg:.0%}, {vf:.0%})"
        else:
            trpo = f"{share['trpo']:.0%}"
        rate = PHYSICS_RATE.get(task)
        if steps == 0:
            per, alone, ratio = f"{cpu / len(runs):.0f} per run", "-", "-"
        else:
            per_m = cpu / steps * 1e6
            alone_m = 1e6 / rate if rate else float("nan")
            per, alone, ratio = f"{per_m:.0f}", f"{alone_m:.0f}", f"{per_m / alone_m:.1f}x"
        print(f"| `{task}` | {learner} | {len(runs)} | {per} | {alone} | {ratio} | "
              f"{share['physics']:.0%} | {share['policy']:.0%} | {share['reward_model']:.0%} | "
              f"{share['relabel']:.0%} | {trpo} | {share['evaluation']:.0%} |")


if __name__ == "__main__":
    main()
