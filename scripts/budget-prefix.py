#!/usr/bin/env python3
"""Checks that a longer run's learning curve begins with the shorter run's, bit for bit.

Nothing in a run depends on its budget (the evaluation points fall every `eval_every`
iterations, whatever the budget), so a run of the same task, learner, seed, dataset size and
config with a larger budget must repeat the shorter run's curve point for point before going on.
For every run file in LONG_CELL with a namesake in SHORT_CELL, prints the number of shared
points, whether they are equal to the bit, and both runs' final scores; exits 1 if any differ.

    scripts/budget-prefix.py LONG_CELL SHORT_CELL
    scripts/budget-prefix.py docs/results/experiments/simple-humanoid-25m/trajectories-80 \\
        docs/results/figure2/simple-humanoid/trajectories-80
"""
import json
import pathlib
import sys

if len(sys.argv) != 3:
    raise SystemExit(__doc__)
long_cell, short_cell = (pathlib.Path(a) / "runs" for a in sys.argv[1:])
different = 0
checked = 0
for path in sorted(long_cell.glob("*.json")):
    twin = short_cell / path.name
    if not twin.exists():
        continue
    long, short = (json.loads(p.read_text()) for p in (path, twin))
    n = len(short["curve"])
    same = long["curve"][:n] == short["curve"]
    checked += 1
    different += not same
    print(
        f"{path.stem}: first {n} of {len(long['curve'])} points "
        f"{'identical' if same else 'DIFFER'}; final score "
        f"{short['final_score']:.3f} at {short['env_steps']:,} steps, "
        f"{long['final_score']:.3f} at {long['env_steps']:,}"
    )
if checked == 0:
    raise SystemExit(f"no run file of {long_cell} has a namesake in {short_cell}")
sys.exit(1 if different else 0)
