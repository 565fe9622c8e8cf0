#!/usr/bin/env bash
# Absorbing states (Kostrikov et al., DAC, ICLR 2019), measured: GCL, GAIL and EB-GAIL with
# `adversarial.absorbing = true` on cart-pole, mountain car (terminates at the goal), the
# cart-pole swing-up and Hopper (5 seeds, the default budgets and trajectory counts), into
# docs/results/experiments/absorbing/TASK/, against the default runs in docs/results/figure2/.
# Resumable: finished runs are skipped.
#
#   scripts/absorbing-sweep.sh
set -euo pipefail
cd "$(dirname "$0")/.."
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
bin="$(compare_binary)"
# `--set` for each learner of a comma-separated list.
sets_for() { local IFS=,; for l in $1; do printf -- '--set\n%s.adversarial.absorbing=true\n' "$l"; done; }
run() { # TASK LEARNERS
  mapfile -t sets < <(sets_for "$2")
  "$bin" --threads 1 --task "$1" --learners "$2" "${sets[@]}" \
    --out "docs/results/experiments/absorbing/$1"
}
for task in cartpole mountain-car cartpole-swingup; do run "$task" gcl,gail,ebgail; done
# Hopper's GAIL and EB-GAIL first (about 7 minutes a run on one thread), then GCL.
run hopper gail,ebgail
run hopper gcl
