#!/usr/bin/env python3
"""What the whole Figure-2 grid would cost if the learners' own work were free: its physics floor.

    compare plan --task all --seeds 10 --out docs/results/figure2 \\
        --costs-from docs/results/calibration | scripts/physics-floor.py docs/results/figure2

Reads the plan's JSON lines (one per run of the grid, finished or not, each with the plan's
estimate of its CPU seconds) from stdin. A finished run counts at its own measured cost
(`cpu_seconds`, or `wall_seconds` for the runs recorded before CPU time was); a run still to do
counts at the plan's estimate. Each run file's `time_spent` splits its wall time into parts, and
the physics share of a task and learner is the mean of `physics / wall_seconds` over its run
files; applied to the CPU cost it gives the seconds the physics alone would take. A learner
with no run file carrying `time_spent` (BC counts no environment steps) gets share 0.

Prints a Markdown table per task and the totals, in CPU-hours and in hours of a two-core
machine running two one-thread processes.
"""
from __future__ import annotations

import json
import os
import sys
from collections import defaultdict

PROCESSES = 2


def run_file(root: str, run: dict) -> str:
    return os.path.join(root, run["task"], f"trajectories-{run['trajectories']}", "runs",
                        f"{run['learner']}-seed{run['seed']}.json")


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = sys.argv[1]
    if not os.path.isdir(root):
        print(f"physics-floor: {root}: not a directory", file=sys.stderr)
        return 2
    plan = []
    for number, line in enumerate(sys.stdin, 1):
        line = line.strip()
        if not line:
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as e:
            print(f"physics-floor: stdin line {number}: not JSON ({e})", file=sys.stderr)
            return 2
        if "learner" in row:
            plan.append(row)
    if not plan:
        print("physics-floor: no runs on stdin (pipe `compare plan ...` into it)", file=sys.stderr)
        return 2

    measured = {}
    shares = defaultdict(list)
    for run in plan:
        if not run["finished"]:
            continue
        path = run_file(root, run)
        try:
            with open(path) as f:
                record = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            print(f"physics-floor: {path}: {e}", file=sys.stderr)
            return 2
        cost = record.get("cpu_seconds") or record.get("wall_seconds")
        if cost is None:
            print(f"physics-floor: {path}: neither cpu_seconds nor wall_seconds", file=sys.stderr)
            return 2
        measured[run["index"]] = cost
        spent, wall = record.get("time_spent"), record.get("wall_seconds")
        if spent and wall:
            shares[(run["task"], run["learner"])].append(spent["physics"] / wall)

    rows = defaultdict(lambda: [0.0, 0.0, 0.0])  # done, to do, physics floor (CPU seconds)
    missing_estimate = 0
    for run in plan:
        key = (run["task"], run["learner"])
        share = sum(shares[key]) / len(shares[key]) if shares[key] else 0.0
        if run["index"] in measured:
            cost = measured[run["index"]]
            rows[run["task"]][0] += cost
        else:
            cost = run.get("estimated_cpu_seconds")
            if cost is None:
                missing_estimate += 1
                continue
            rows[run["task"]][1] += cost
        rows[run["task"]][2] += cost * share

    print("| task | finished, CPU-h | to do, CPU-h (plan) | whole, CPU-h | physics alone, CPU-h | physics share |")
    print("|---|---|---|---|---|---|")
    def line(name: str, done: float, todo: float, floor: float) -> str:
        whole = done + todo
        share = f"{floor / whole:.0%}" if whole else "-"
        return (f"| {name} | {done / 3600:.1f} | {todo / 3600:.1f} | {whole / 3600:.1f} | "
                f"{floor / 3600:.1f} | {share} |")

    for task, costs in rows.items():
        print(line(f"`{task}`", *costs))
    done, todo, floor = (sum(costs[k] for costs in rows.values()) for k in range(3))
    print(line("all", done, todo, floor))
    print()
    print(f"Whole grid: {(done + todo) / 3600:.1f} CPU-hours, {(done + todo) / 3600 / PROCESSES:.1f} hours "
          f"of {PROCESSES} one-thread processes; physics alone {floor / 3600:.1f} CPU-hours, "
          f"{floor / 3600 / PROCESSES:.1f} hours.")
    if missing_estimate:
        print(f"{missing_estimate} runs to do have no estimate and are left out.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
