#!/usr/bin/env python3
"""Checks that a longer run's learning curve begins with the shorter run's, bit for bit.

Nothing in a run depends on its budget (the evaluation points fall every `eval_every`
iterations, whatever the budget), so a run of the same task, learner, seed, dataset size and
config with a larger budget must repeat the shorter run's curve point for point before going on.
For every run file in LONG_CELL with a namesake in SHORT_CELL, prints the number of shared
points, whether they are equal to the bit, and both runs' final scores; exits 1 if any differ.
Then, for each long run, what the budget study reads from its curve: the steps of the first
point at 0.9 or more, the steps from which it stays there, how many later points fall below
0.9 (and the lowest), and the mean score over the steps LO..HI (default: the last fifth of the
long run's budget).

    scripts/budget-prefix.py LONG_CELL SHORT_CELL [LO HI]
    scripts/budget-prefix.py docs/results/experiments/simple-humanoid-25m/trajectories-80 \\
        docs/results/figure2/simple-humanoid/trajectories-80
"""
import json
import pathlib
import sys

if len(sys.argv) not in (3, 5):
    raise SystemExit(__doc__)
long_cell, short_cell = (pathlib.Path(a) / "runs" for a in sys.argv[1:3])
window = tuple(float(a) for a in sys.argv[3:5])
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
LEVEL = 0.9
for path in sorted(long_cell.glob("*.json")):
    run = json.loads(path.read_text())
    curve = run["curve"]
    lo, hi = window or (0.8 * run["settings"]["budget"], run["settings"]["budget"])
    first = next((i for i, p in enumerate(curve) if p[1] >= LEVEL), None)
    stays = next(
        (p[0] for i, p in enumerate(curve) if all(q[1] >= LEVEL for q in curve[i:])), None
    )
    later = [p[1] for p in curve[first:] if p[1] < LEVEL] if first is not None else []
    inside = [p[1] for p in curve if lo <= p[0] <= hi]
    print(
        f"{path.stem}: first at {LEVEL}: "
        f"{curve[first][0]:,} steps; " if first is not None else f"{path.stem}: never at {LEVEL}; ",
        end="",
    )
    print(
        f"there to stay from {stays:,}; " if stays is not None else "never there to stay; ",
        f"{len(later)} later points below {LEVEL}"
        + (f" (lowest {min(later):.2f})" if later else "")
        + (f"; mean {sum(inside) / len(inside):.3f} over {lo:,.0f}..{hi:,.0f} steps" if inside else ""),
        sep="",
    )
sys.exit(1 if different else 0)
