#!/usr/bin/env bash
# What the middle dataset sizes add to the verdict, measured on the tasks whose size axis is
# complete: the grid's report on those tasks as they are, and again with the adversarial
# learners' runs at the middle sizes taken out (BC keeps every size; its score is the one that
# moves with the data). Both reports are written to a scratch folder and their verdicts printed
# one after the other; nothing under docs/ is touched.
#
#   scripts/size-axis-check.sh                  # the basic tasks and Hopper
#   TASKS=hopper scripts/size-axis-check.sh     # any tasks, each with its own sizes
#
# The middle sizes are every size but a task's smallest and largest.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/compare-binary.sh
bin="$(compare_binary)"
tasks="${TASKS:-cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum,hopper}"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
IFS=, read -r -a list <<< "$tasks"
mkdir -p "$scratch/all" "$scratch/ends"
for t in "${list[@]}"; do
  cp -r "docs/results/figure2/$t" "$scratch/all/$t"
  cp -r "docs/results/figure2/$t" "$scratch/ends/$t"
  mapfile -t sizes < <(ls "$scratch/ends/$t" | sed -n 's/^trajectories-//p' | sort -n)
  for ((k = 1; k + 1 < ${#sizes[@]}; k++)); do
    rm -f "$scratch/ends/$t/trajectories-${sizes[$k]}"/runs/{gcl,gail,ebgail}-seed*.json
  done
done
for grid in all ends; do
  "$bin" report "$scratch/$grid" > "$scratch/$grid.log" 2>&1 \
    || { cat "$scratch/$grid.log" >&2; exit 1; }
done
echo "== every size ($tasks)"
cat "$scratch/all/verdict.md"
echo
echo "== smallest and largest sizes only, for GCL, GAIL and EB-GAIL"
cat "$scratch/ends/verdict.md"
