#!/usr/bin/env python3
"""The compute a results directory's finished runs took, per task and dataset size.

    scripts/measured-cost.py docs/results/figure2 [--since EPOCH_SECONDS] [--blocks]
    scripts/measured-cost.py docs/results/figure2 --changed-since REV [--until REV2] [--blocks]

Sums each run file's `cpu_seconds` (CPU time of all threads, recorded since commit cb211a8) and
`wall_seconds`; runs written before CPU time was recorded are counted separately, by wall time.
With --since, only run files modified after that time count (the runs made since then; a fresh
clone gives every file the clone's time, so this works only in the tree that ran them).
With --changed-since, only run files that git sees added or changed after commit REV count:
up to commit REV2 with --until, else up to the working tree, untracked files included (the
runs that a range of commits added or changed, in any clone).
With --blocks, the rows are the blocks of `scripts/figure2.sh` (1: Walker, Half-Cheetah and
Swimmer at 25 trajectories, the humanoids at 80; 2: the basic tasks at 1, 4, 7, 10; 3: Hopper
and Ant at 4, 11, 18, 25) and the rest of the grid, from each run file's own task and size.
Under the table, the CPU models the counted runs were made on (each run file's `cpu`, recorded
since 2026-12-24): CPU seconds are comparable only between runs of one model.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import defaultdict

BASIC = {"cartpole", "cartpole-swingup", "mountain-car", "acrobot", "double-pendulum"}
BLOCK_1 = {("walker", 25), ("half-cheetah", 25), ("swimmer", 25),
           ("simple-humanoid", 80), ("humanoid", 80)}


def block(task: str, trajectories: int) -> str:
    """The block of `scripts/figure2.sh` that a run of this task and dataset size belongs to."""
    if (task, trajectories) in BLOCK_1:
        return "1"
    if task in BASIC and trajectories in (1, 4, 7, 10):
        return "2"
    if task in ("hopper", "ant") and trajectories in (4, 11, 18, 25):
        return "3"
    return "rest of the grid"


def changed_run_files(directory: str, rev: str, until: str | None) -> set[str]:
    """The files under `directory` that git sees added or changed after `rev` (to `until`, or
    to the working tree with its untracked files), as real paths."""
    def git(*argv: str) -> list[str]:
        out = subprocess.run(["git", *argv], capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"measured-cost.py: git {' '.join(argv)}: {out.stderr.strip()}")
        return out.stdout.splitlines()

    top = git("rev-parse", "--show-toplevel")[0]
    names = git("diff", "--name-only", "--diff-filter=AM", rev, *([until] if until else []),
                "--", directory)
    if until is None:
        names += git("ls-files", "--others", "--exclude-standard", "--full-name", "--", directory)
    return {os.path.realpath(os.path.join(top, n)) for n in names}


def main() -> None:
    args = sys.argv[1:]
    rev = until = None
    if "--changed-since" in args:
        i = args.index("--changed-since")
        rev = args[i + 1]
        del args[i : i + 2]
        if "--until" in args:
            j = args.index("--until")
            until = args[j + 1]
            del args[j : j + 2]
    since = 0.0
    if "--since" in args:
        i = args.index("--since")
        since = float(args[i + 1])
        del args[i : i + 2]
    by_block = "--blocks" in args
    if by_block:
        args.remove("--blocks")
    if len(args) != 1:
        sys.exit(__doc__)
    only = changed_run_files(args[0], rev, until) if rev else None
    rows = defaultdict(lambda: [0, 0.0, 0.0, 0, 0.0])  # runs, cpu s, wall s, old runs, old wall s
    by_cpu = defaultdict(lambda: [0, 0.0])  # runs, cpu s
    for dirpath, _, files in os.walk(args[0]):
        if os.path.basename(dirpath) != "runs":
            continue
        for name in files:
            path = os.path.join(dirpath, name)
            if not name.endswith(".json") or os.path.getmtime(path) < since:
                continue
            if only is not None and os.path.realpath(path) not in only:
                continue
            run = json.load(open(path))
            task, n = run["settings"]["task"], run["settings"]["trajectories"]
            row = rows[(block(task, n),) if by_block else (f"`{task}`", n)]
            model = by_cpu[run.get("cpu") or "not recorded"]
            model[0] += 1
            model[1] += run.get("cpu_seconds") or 0.0
            if run.get("cpu_seconds") is not None:
                row[0] += 1
                row[1] += run["cpu_seconds"]
                row[2] += run["wall_seconds"]
            else:
                row[3] += 1
                row[4] += run["wall_seconds"]
    head = "| block |" if by_block else "| task | trajectories |"
    print(f"{head} runs with CPU time | CPU-hours | wall-hours | older runs (wall-hours) |")
    print("|---" * (head.count("|") - 1) + "|---|---|---|---|")
    total = [0, 0.0, 0.0, 0, 0.0]
    for key, row in sorted(rows.items()):
        cells = " | ".join(str(k) for k in key)
        print(f"| {cells} | {row[0]} | {row[1] / 3600:.2f} | {row[2] / 3600:.2f} | {row[3]} ({row[4] / 3600:.2f}) |")
        total = [a + b for a, b in zip(total, row)]
    blank = " |" * (len(key) - 1) if rows else ""
    print(f"| all |{blank} {total[0]} | {total[1] / 3600:.2f} | {total[2] / 3600:.2f} | {total[3]} ({total[4] / 3600:.2f}) |")
    if by_cpu:
        models = "; ".join(f"{name}: {runs} runs, {cpu / 3600:.2f} CPU-hours"
                           for name, (runs, cpu) in sorted(by_cpu.items()))
        print(f"\nCPU models: {models}.")


if __name__ == "__main__":
    main()
