#!/usr/bin/env bash
# Rewrites the MuJoCo results from their run files: each panel's report in its own folder
# (docs/results/mujoco/TASK-mujoco, and budget studies such as TASK-mujoco-25m), then the
# panels at the protocol's budget (`*-mujoco`) reported together into docs/results/mujoco: the
# tasks' combined table, claims and verdict. Needs a compare built with `--features mujoco`.
#
#   scripts/mujoco-report.sh path/to/compare
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:?usage: scripts/mujoco-report.sh COMPARE_BUILT_WITH_MUJOCO}"
panels=()
for panel in docs/results/mujoco/*/; do
  panel="${panel%/}"
  if compgen -G "$panel/trajectories-*/runs/*.json" > /dev/null; then
    "$bin" report "$panel" > /dev/null
    if [[ "$panel" == *-mujoco ]]; then
      panels+=("$panel")
    fi
  fi
done
if [ "${#panels[@]}" -gt 0 ]; then
  "$bin" report "${panels[@]}" --to docs/results/mujoco > /dev/null
fi
