#!/usr/bin/env bash
# The entropy term of Algorithm 1's policy step (`- lambda H(pi)`), measured: GAIL and EB-GAIL
# with `trpo.entropy_coef = LAMBDA` on the cart-pole swing-up, the double pendulum and Hopper
# (5 seeds, the default budgets and trajectory counts), against the committed lambda = 0 runs in
# docs/results/figure2/.
#
#   scripts/entropy-sweep.sh 0.01      # writes docs/results/experiments/entropy-0.01/TASK/
#
# One process per learner (one thread each, so both cores are busy; they write different run
# files); results do not depend on the thread count. Resumable: finished runs are skipped.
# `compare report` then writes the summaries and figures of both learners together.
set -euo pipefail
cd "$(dirname "$0")/.."
lambda="${1:?usage: scripts/entropy-sweep.sh LAMBDA}"
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
bin="$(compare_binary)"
tasks=(cartpole-swingup double-pendulum hopper)
for learner in gail ebgail; do
  (
    for task in "${tasks[@]}"; do
      "$bin" --threads 1 --task "$task" --learners "$learner" \
        --set "$learner.adversarial.trpo.entropy_coef=$lambda" --out "docs/results/experiments/entropy-$lambda/$task"
    done
  ) &
done
wait
"$bin" report "docs/results/experiments/entropy-$lambda"
