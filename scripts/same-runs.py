#!/usr/bin/env python3
"""Checks that reruns reproduce committed runs: every run file under RERUN (TASK or
TASK/trajectories-N folders, as `compare --out` writes them) against the file of the same path
under COMMITTED, field by field, leaving out the fields a rerun may change
(`timing_fields.RUN`: what the machine measured and what it ran on; runs written before some
of them were recorded lack them). Prints one line per differing file and a count; exits 1 if
any differs or has no counterpart. The seed count and the learner list of the sweep that made
a run (`settings.seeds`, `settings.learners`) are left out too: a run's numbers do not depend
on them, seed 3 of a 5-seed sweep is seed 3 of a 10-seed one, and GAIL's run of `--learners
gail` is its run of all four (a sweep reuses it, as it does one with another seed count).

    scripts/same-runs.py /tmp/rerun/cartpole docs/results/figure2/cartpole
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import timing_fields  # noqa: E402  (beside this script)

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
        fields = (set(a) | set(b)) - timing_fields.RUN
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
