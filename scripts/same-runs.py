#!/usr/bin/env python3
"""Checks that reruns reproduce committed runs: every run file under RERUN (TASK or
TASK/trajectories-N folders, as `compare --out` writes them) against the file of the same path
under COMMITTED, field by field, leaving out what depends on the machine's load (wall and CPU
seconds, the cost split). Prints one line per differing file and a count; exits 1 if any
differs or has no counterpart. The thread count, the physics build and the CPU model a run
records are left out too: results do not depend on them (runs written before they were
recorded lack the fields). So are the seed count and the learner list of the sweep that made
a run (`settings.seeds`, `settings.learners`), which a run's numbers do not depend on either:
seed 3 of a 5-seed sweep is seed 3 of a 10-seed one, and GAIL's run of `--learners gail` is
its run of all four (a sweep reuses it, as it does one with another seed count).

    scripts/same-runs.py /tmp/rerun/cartpole docs/results/figure2/cartpole
"""
import json
import sys
from pathlib import Path

# Measured times and the machine (threads, physics build, CPU model): the only fields a rerun
# may change.
TIMING = {"wall_seconds", "cpu_seconds", "cost", "time_spent", "threads", "physics_build", "cpu"}
# What a sweep ran beside a run: not part of the run.
SWEEP = ("seeds", "learners")


def main(rerun: Path, committed: Path) -> int:
    files = sorted(rerun.rglob("runs/*.json"))
    if not files:
        print(f"{rerun}: no run files", file=sys.stderr)
        return 1
    bad = 0
    for new in files:
        old = committed / new.relative_to(rerun)
        if not old.exists():
            print(f"{old}: missing (rerun has {new})")
            bad += 1
            continue
        a, b = json.loads(new.read_text()), json.loads(old.read_text())
        for run in (a, b):
            for key in SWEEP:
                run.get("settings", {}).pop(key, None)
        fields = (set(a) | set(b)) - TIMING
        differ = sorted(k for k in fields if a.get(k) != b.get(k))
        if differ:
            print(f"{new.relative_to(rerun)}: differs in {', '.join(differ)}")
            bad += 1
    print(f"{len(files) - bad} of {len(files)} run files identical apart from timing")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
