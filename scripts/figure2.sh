#!/usr/bin/env bash
# The paper's Figure 2 from our own runs, block by block, into docs/results/figure2/TASK/
# (one folder per dataset size), then merged into docs/results/figure2/summary.json,
# figure2.png and aggregate.png by `compare report`. Resumable: kill it at any time and rerun;
# finished runs are skipped (only the runs in flight are lost).
#
#   scripts/figure2.sh 1        # Walker, Half-Cheetah, Swimmer (25 traj.), Simple Humanoid and
#                               # Humanoid (80 traj.), 5 seeds, the protocol's budget
#   scripts/figure2.sh 2        # the five basic tasks over 1, 4, 7, 10 trajectories, 10 seeds
#   scripts/figure2.sh 3        # Hopper and Ant over 4, 11, 18, 25 trajectories, 5 seeds
#   scripts/figure2.sh all      # every task at the protocol's sizes, 10 seeds (the whole figure)
#   scripts/figure2.sh report   # only merge what is finished
#
# TASKS=cartpole,acrobot runs only those tasks of the block; JOBS=2 (the default) runs the
# block's tasks in two processes of one thread each (results do not depend on threads).
set -euo pipefail
cd "$(dirname "$0")/.."
block="${1:?usage: scripts/figure2.sh 1|2|3|all|report}"
out=docs/results/figure2
case "$block" in
  1) tasks=walker,half-cheetah,swimmer,simple-humanoid,humanoid; grid=(--seeds 5) ;;
  2) tasks=cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum
     grid=(--trajectories 1,4,7,10 --seeds 10) ;;
  3) tasks=hopper,ant; grid=(--trajectories 4,11,18,25 --seeds 5) ;;
  all) tasks=cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum,swimmer,hopper,walker,half-cheetah,ant,simple-humanoid,humanoid
     grid=(--seeds 10) ;;
  report) tasks="" ;;
  *) echo "unknown block $block: 1, 2, 3, all or report" >&2; exit 2 ;;
esac
tasks="${TASKS:-$tasks}"
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
bin="$(compare_binary)"
if [ -n "$tasks" ]; then
  IFS=, read -r -a list <<< "$tasks"
  jobs="${JOBS:-2}"
  for ((j = 0; j < jobs; j++)); do
    (
      for ((k = j; k < ${#list[@]}; k += jobs)); do
        t="${list[$k]}"
        # `all` uses each task's protocol sizes; `--task all` is not used so that each task
        # keeps its own folder even when run alone.
        extra=()
        if [ "$block" = all ]; then
          case "$t" in
            cartpole|cartpole-swingup|mountain-car|acrobot|double-pendulum) extra=(--trajectories 1,4,7,10) ;;
            simple-humanoid|humanoid) extra=(--trajectories 80,160,240) ;;
            *) extra=(--trajectories 4,11,18,25) ;;
          esac
        fi
        # The calibration runs price the runs of tasks the grid has not run yet (plan, ETA).
        "$bin" --threads 1 --task "$t" "${grid[@]}" "${extra[@]}" --out "$out/$t" \
          --costs-from docs/results/calibration \
          > "$out/.log-$t.txt" 2>&1 || echo "$t failed: see $out/.log-$t.txt" >&2
      done
    ) &
  done
  wait
fi
"$bin" report "$out"
