#!/usr/bin/env python3
"""The compute a results directory's finished runs took, per task and dataset size.

    scripts/measured-cost.py docs/results/figure2 [--since EPOCH_SECONDS]

Sums each run file's `cpu_seconds` (CPU time of all threads, recorded since session 7) and
`wall_seconds`; runs written before CPU time was recorded are counted separately, by wall time.
With --since, only run files modified after that time count (one session's block).
"""
import json
import os
import sys
from collections import defaultdict


def main() -> None:
    args = sys.argv[1:]
    since = 0.0
    if "--since" in args:
        i = args.index("--since")
        since = float(args[i + 1])
        del args[i : i + 2]
    if len(args) != 1:
        sys.exit(__doc__)
    rows = defaultdict(lambda: [0, 0.0, 0.0, 0, 0.0])  # runs, cpu s, wall s, old runs, old wall s
    for dirpath, _, files in os.walk(args[0]):
        if os.path.basename(dirpath) != "runs":
            continue
        for name in files:
            path = os.path.join(dirpath, name)
            if not name.endswith(".json") or os.path.getmtime(path) < since:
                continue
            run = json.load(open(path))
            key = (run["settings"]["task"], run["settings"]["trajectories"])
            row = rows[key]
            if run.get("cpu_seconds") is not None:
                row[0] += 1
                row[1] += run["cpu_seconds"]
                row[2] += run["wall_seconds"]
            else:
                row[3] += 1
                row[4] += run["wall_seconds"]
    print("| task | trajectories | runs with CPU time | CPU-hours | wall-hours | older runs (wall-hours) |")
    print("|---|---|---|---|---|---|")
    total = [0, 0.0, 0.0, 0, 0.0]
    for (task, n), row in sorted(rows.items()):
        print(f"| `{task}` | {n} | {row[0]} | {row[1] / 3600:.2f} | {row[2] / 3600:.2f} | {row[3]} ({row[4] / 3600:.2f}) |")
        total = [a + b for a, b in zip(total, row)]
    print(f"| all | | {total[0]} | {total[1] / 3600:.2f} | {total[2] / 3600:.2f} | {total[3]} ({total[4] / 3600:.2f}) |")


if __name__ == "__main__":
    main()
