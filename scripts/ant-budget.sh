#!/usr/bin/env bash
# Where do the adversarial learners' curves flatten on Ant? (issue on Figure 2's budgets and the
# issue on the learners' shortfalls.) At the protocol's 5M steps the committed curves are still
# rising steeply (GAIL +0.38, EB-GAIL +0.29 over the last 1M), so block 3's Ant runs wait for
# this. EB-GAIL and GAIL with SEEDS seeds each (default 2) and GCL with GCL_SEEDS (default 1),
# 10M steps, 25 trajectories, one thread each in three processes side by side, into
# docs/results/experiments/ant-10m/; resumable (finished runs are skipped, only runs in flight
# are lost). About 31 minutes of one core per run (EB-GAIL and GAIL seed 0: 1,894 and 1,848
# CPU seconds). Ends with the report, whose plateau check
# says whether each learner's mean curve still moved by 0.03 or more over the last 2M steps.
#
#   scripts/ant-budget.sh          # seeds 0-1
#   SEEDS=5 scripts/ant-budget.sh  # seeds 0-4, reusing the finished ones
set -euo pipefail
cd "$(dirname "$0")/.."
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
bin="$(compare_binary)"
out=docs/results/experiments/ant-10m
mkdir -p "$out"
for learner in ebgail gail gcl; do
  # GCL, whose curve on Ant is still climbing back from below the random policy at 5M steps,
  # gets GCL_SEEDS seeds (default 1).
  seeds="${SEEDS:-2}"
  [ "$learner" = gcl ] && seeds="${GCL_SEEDS:-1}"
  "$bin" --threads 1 --task ant --learners "$learner" --seeds "$seeds" --budget 10000000 \
    --out "$out" --costs-from docs/results/figure2/ant > "$out/.log-$learner.txt" 2>&1 &
done
wait
"$bin" report "$out"
