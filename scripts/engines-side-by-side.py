#!/usr/bin/env python3
"""The same comparison on both physics engines: for every locomotion task with a MuJoCo panel
(docs/results/mujoco/TASK-mujoco), each learner's scaled score on rapier version 1 (Figure 2's
cell, docs/results/figure2/TASK) beside MuJoCo's, at every dataset size both have run, with
P(EB-GAIL > GAIL) on each and the learners in order of their IQM. Reads the committed
`summary.json` files only; prints a Markdown table (docs/mujoco.md has the reading).

    python3 scripts/engines-side-by-side.py

P(EB-GAIL > GAIL) here is the point estimate over all pairs of runs (ties count half), as in
`claims.md`; its bootstrap interval is in each panel's and task's report. Seed counts can
differ between the engines (Figure 2 adds seeds 5-9 cell by cell), and are shown.
"""
import json
from pathlib import Path

root = Path(__file__).resolve().parent.parent
LEARNERS = ("bc", "gcl", "gail", "ebgail")
NAMES = {"bc": "BC", "gcl": "GCL", "gail": "GAIL", "ebgail": "EB-GAIL"}
# The paper's order of the locomotion tasks that have a MuJoCo twin.
TASKS = ("swimmer", "hopper", "walker", "half-cheetah", "ant", "humanoid")


def sizes_of(summary: Path) -> dict:
    """{trajectories: {learner: (iqm, lo, hi, scores)}} of one task's summary.json."""
    task = json.loads(summary.read_text())["tasks"][0]
    return {
        size["trajectories"]: {
            learner["name"]: (learner["iqm"]["point"], learner["iqm"]["lo"],
                              learner["iqm"]["hi"], learner["scores"])
            for learner in size["learners"]
        }
        for size in task["sizes"]
    }


def improvement(xs: list, ys: list) -> float:
    wins = sum((x > y) + 0.5 * (x == y) for x in xs for y in ys)
    return wins / (len(xs) * len(ys))


def main() -> None:
    print("| task | trajectories | engine | seeds | " + " | ".join(NAMES[name] for name in LEARNERS)
          + " | P(EB-GAIL > GAIL) | by IQM |")
    print("|---|---|---|---|" + "---|" * len(LEARNERS) + "---|---|")
    for task in TASKS:
        panel = root / "docs/results/mujoco" / f"{task}-mujoco" / "summary.json"
        rapier = root / "docs/results/figure2" / task / "summary.json"
        if not (panel.exists() and rapier.exists()):
            continue
        engines = {"rapier v1": sizes_of(rapier), "MuJoCo": sizes_of(panel)}
        # The sizes at which both engines have every learner (Figure 2 has BC at every size
        # before the adversarial learners reach it).
        common = sorted(
            size for size in set.intersection(*(set(e) for e in engines.values()))
            if all(name in e[size] for e in engines.values() for name in LEARNERS)
        )
        for size in common:
            for engine, sizes in engines.items():
                cell = sizes[size]
                seeds = "/".join(str(len(cell[name][3])) for name in LEARNERS)
                scores = " | ".join(f"{cell[n][0]:.2f} [{cell[n][1]:.2f}, {cell[n][2]:.2f}]"
                                    for n in LEARNERS)
                p = improvement(cell["ebgail"][3], cell["gail"][3])
                order = " > ".join(NAMES[n] for n in sorted(LEARNERS, key=lambda n: -cell[n][0]))
                print(f"| `{task}` | {size} | {engine} | {seeds} | {scores} | {p:.2f} | {order} |")


if __name__ == "__main__":
    main()
