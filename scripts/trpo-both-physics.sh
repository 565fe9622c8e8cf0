#!/usr/bin/env bash
# TRPO's learning curve on each locomotion robot on rapier v1 and on MuJoCo, with the experts'
# recipe (seed 0, 50,000 steps per iteration): the fidelity table's last yardstick, how the
# same learner fares on the two engines. Trains into a scratch experts folder (nothing
# committed is touched) and prints a Markdown table of the mean training return at a few step
# counts. Installs what it needs: the pinned MuJoCo (scripts/mujoco-setup.sh) and a release
# build of compare with the MuJoCo feature.
#
#   scripts/trpo-both-physics.sh                      # Hopper, Walker, Half-Cheetah, Ant; 2M steps
#   ROBOTS=hopper ITERATIONS=100 scripts/trpo-both-physics.sh
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/mujoco-setup.sh > /dev/null
cargo build --release -q -p compare --features mujoco
bin="$(mktemp -d)/compare"
cp target/release/compare "$bin"
robots="${ROBOTS:-hopper,walker,half-cheetah,ant}"
iterations="${ITERATIONS:-40}"
scratch="$(mktemp -d)"
logs="$scratch/logs"
mkdir -p "$logs"
IFS=, read -r -a list <<< "$robots"
for robot in "${list[@]}"; do
  for task in "$robot" "$robot-mujoco"; do
    # An expert run that misses the criterion in so few iterations exits non-zero: its log is
    # still the curve.
    "$bin" expert --task "$task" --iterations "$iterations" --threads "${THREADS:-1}" \
      --experts "$scratch" > "$logs/$task.txt" 2>&1 || true
  done
done
python3 - "$logs" "$robots" <<'PY'
import re, sys
from pathlib import Path
logs, robots = Path(sys.argv[1]), sys.argv[2].split(",")
line = re.compile(r"it\s+\d+ steps\s+(\d+) train return\s+(-?[\d.]+)")
def curve(task):
    text = (logs / f"{task}.txt").read_text()
    return [(int(s), float(r)) for s, r in line.findall(text)]
last = min(max((s for s, _ in curve(t)), default=0)
           for r in robots for t in (r, f"{r}-mujoco"))
marks = [m for m in (250_000, 500_000, 1_000_000, 2_000_000, 5_000_000, 10_000_000) if m <= last]
print("| robot | engine | " + " | ".join(f"{m / 1e6:g}M" for m in marks) + " |")
print("|---|---|" + "---|" * len(marks))
for robot in robots:
    for task, engine in [(robot, "rapier v1"), (f"{robot}-mujoco", "MuJoCo")]:
        points = curve(task)
        cells = []
        for m in marks:
            # The mean training return of the iteration that ends at the mark.
            at = [r for s, r in points if s == m]
            cells.append(f"{at[0]:.0f}" if at else "")
        print(f"| {robot} | {engine} | " + " | ".join(cells) + " |")
PY
