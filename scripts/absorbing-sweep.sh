#!/usr/bin/env bash
# Absorbing states (Kostrikov et al., DAC, ICLR 2019), measured: GCL, GAIL and EB-GAIL with
# `adversarial.absorbing = true` on cart-pole, mountain car (terminates at the goal), the
# cart-pole swing-up and Hopper (5 seeds, the default budgets and trajectory counts), into
# docs/results/experiments/absorbing/TASK/, against the default runs in docs/results/figure2/.
# Resumable: finished runs are skipped.
#
#   scripts/absorbing-sweep.sh          # absorbing rows weigh one step (DAC's replay)
#   scripts/absorbing-sweep.sh tail     # ... weigh their discounted tail, 1 / (1 - gamma)
#                                       # steps (`adversarial.absorbing_weight = "Tail"`), into
#                                       # docs/results/experiments/absorbing-tail/TASK/
#   TASKS=cartpole,mountain-car scripts/absorbing-sweep.sh tail   # only these tasks
set -euo pipefail
cd "$(dirname "$0")/.."
variant="${1:-one-step}"
case "$variant" in
  one-step) out=docs/results/experiments/absorbing; fields=(absorbing=true) ;;
  tail) out=docs/results/experiments/absorbing-tail; fields=(absorbing=true 'absorbing_weight="Tail"') ;;
  *) echo "unknown variant $variant: one-step or tail" >&2; exit 2 ;;
esac
tasks="${TASKS:-cartpole,mountain-car,cartpole-swingup,hopper}"
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
bin="$(compare_binary)"
# `--set LEARNER.adversarial.FIELD` for each learner of a comma-separated list and each field.
sets_for() {
  local IFS=,
  for l in $1; do
    for f in "${fields[@]}"; do printf -- '--set\n%s.adversarial.%s\n' "$l" "$f"; done
  done
}
run() { # TASK LEARNERS
  case ",$tasks," in *",$1,"*) ;; *) return 0 ;; esac
  mapfile -t sets < <(sets_for "$2")
  "$bin" --threads 1 --task "$1" --learners "$2" "${sets[@]}" --out "$out/$1"
}
for task in cartpole mountain-car cartpole-swingup; do run "$task" gcl,gail,ebgail; done
# Hopper's GAIL and EB-GAIL first (about 7 minutes a run on one thread), then GCL.
run hopper gail,ebgail
run hopper gcl
