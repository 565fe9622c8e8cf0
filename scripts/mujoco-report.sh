#!/usr/bin/env bash
# Rewrites the MuJoCo results from their run files: each panel's report in its own folder
# (docs/results/mujoco/TASK-mujoco, counting only runs at the protocol's budget, and budget
# studies such as TASK-mujoco-25m at their own), then the
# panels at the protocol's budget (`*-mujoco`) reported together into docs/results/mujoco: the
# tasks' combined table, claims and verdict; and the 25M-step studies (`*-mujoco-25m`)
# together into docs/results/mujoco/at-gails-budget, their combined files alone (the studies'
# own are in their folders). Needs a compare built with `--features mujoco`.
#
#   scripts/mujoco-report.sh path/to/compare
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:?usage: scripts/mujoco-report.sh COMPARE_BUILT_WITH_MUJOCO}"
panels=()
studies=()
for panel in docs/results/mujoco/*/; do
  panel="${panel%/}"
  if compgen -G "$panel/trajectories-*/runs/*.json" > /dev/null; then
    if [[ "$panel" == *-mujoco ]]; then
      # A panel stands for the protocol, as Figure 2 does: only runs at its budget count.
      "$bin" report "$panel" --protocol-budgets > /dev/null
      panels+=("$panel")
    else
      "$bin" report "$panel" > /dev/null
      if [[ "$panel" == *-mujoco-25m ]]; then
        studies+=("$panel")
      fi
    fi
  fi
done
if [ "${#panels[@]}" -gt 0 ]; then
  "$bin" report "${panels[@]}" --to docs/results/mujoco --protocol-budgets > /dev/null
fi
if [ "${#studies[@]}" -gt 0 ]; then
  "$bin" report "${studies[@]}" --to docs/results/mujoco/at-gails-budget --combined-only > /dev/null
fi
