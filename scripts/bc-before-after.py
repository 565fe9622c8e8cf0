#!/usr/bin/env python3
"""BC on every demonstration pair against BC on the protocol's subsampled pairs, per task and
dataset size, as a Markdown table (IQM over seeds [95% bootstrap interval], as `compare report`
computes them into each comparison's summary.json).

    scripts/bc-before-after.py [EVERY_PAIR_DIR] [PROTOCOL_DIR]

EVERY_PAIR_DIR defaults to docs/results/experiments/bc-every-pair (`--set bc.subsample=1`),
PROTOCOL_DIR to docs/results/figure2. A comparison missing from either side is left out.
"""
import json
import pathlib
import sys

root = pathlib.Path(__file__).resolve().parent.parent
every = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else root / "docs/results/experiments/bc-every-pair"
protocol = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else root / "docs/results/figure2"
TASKS = [
    "cartpole", "cartpole-swingup", "mountain-car", "acrobot", "double-pendulum", "swimmer",
    "hopper", "walker", "half-cheetah", "ant", "simple-humanoid", "humanoid",
]


def bc(summary_path):
    """BC's IQM interval and seed count in one comparison's summary.json, or None."""
    if not summary_path.exists():
        return None
    summary = json.loads(summary_path.read_text())
    for learner in summary["learners"]:
        if learner["name"] == "bc" and learner["scores"]:
            i = learner.get("iqm")
            if i is None:
                return None
            return i["point"], i["lo"], i["hi"], len(learner["scores"])
    return None


def cell(v):
    point, lo, hi, seeds = v
    return f"{point:.2f} [{lo:.2f}, {hi:.2f}] ({seeds})"


print("| task | trajectories | BC, every pair | BC, the protocol's pairs | change |")
print("|---|---|---|---|---|")
for task in TASKS:
    sizes = sorted(
        int(p.name.split("-")[1])
        for p in (every / task).glob("trajectories-*")
        if p.is_dir()
    )
    for n in sizes:
        before = bc(every / task / f"trajectories-{n}" / "summary.json")
        after = bc(protocol / task / f"trajectories-{n}" / "summary.json")
        if before is None or after is None:
            continue
        print(f"| `{task}` | {n} | {cell(before)} | {cell(after)} | {after[0] - before[0]:+.2f} |")
