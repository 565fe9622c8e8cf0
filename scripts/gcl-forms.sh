#!/usr/bin/env bash
# GCL on Ant in the forms of the literature that keep its cost learnable (issue on the
# learners' shortfalls), each against the committed default runs in docs/results/figure2/ant/:
#
#   scripts/gcl-forms.sh logistic   # GAN-GCL's logistic discriminator exp(-c)/(exp(-c)+pi)
#                                   # (gcl.objective=Logistic), 5 seeds, 25 trajectories
#   scripts/gcl-forms.sh one-update # the sample-based form with one cost update per policy
#                                   # step instead of 10 (gcl.adversarial.reward_updates=1)
#   scripts/gcl-forms.sh policy-steps
#                                   # the sample-based form with K policy steps per cost
#                                   # update (K=5 by default; gcl.adversarial.
#                                   # policy_steps_per_reward_update=K), the policy's catch-up
#                                   # between cost updates that guided cost learning assumes
#   scripts/gcl-forms.sh lcr        # the sample-based form with Finn et al.'s local-constancy
#                                   # regulariser of weight W (W=0.1 by default;
#                                   # gcl.lcr_weight=W)
#
# Writes docs/results/experiments/gcl-ant-FORM/. Two processes of one thread each (seeds 0-2
# and 3-4 go to different run files); resumable: finished runs are skipped. At Ant's 10M-step
# budget about 30 minutes of one core per run (GCL seed 0 at the defaults: 1,754 CPU seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
form="${1:?usage: scripts/gcl-forms.sh logistic|one-update|policy-steps|lcr}"
case "$form" in
  logistic) set_flag="gcl.objective=Logistic" ;;
  one-update) set_flag="gcl.adversarial.reward_updates=1" ;;
  policy-steps) set_flag="gcl.adversarial.policy_steps_per_reward_update=${K:-5}"
    form="policy-steps-${K:-5}" ;;
  lcr) set_flag="gcl.lcr_weight=${W:-0.1}"; form="lcr-${W:-0.1}" ;;
  *) echo "unknown form $form: logistic, one-update, policy-steps or lcr" >&2; exit 2 ;;
esac
# BIN=path uses an already built compare instead of building one.
source scripts/compare-binary.sh
bin="$(compare_binary)"
out="docs/results/experiments/gcl-ant-$form"
"$bin" --threads 1 --task ant --learners gcl --seeds 5 --set "$set_flag" --out "$out" \
  --shard 0/2 &
"$bin" --threads 1 --task ant --learners gcl --seeds 5 --set "$set_flag" --out "$out" \
  --shard 1/2 &
wait
"$bin" report "$out"
