#!/usr/bin/env bash
# Retrain the basic-task experts that are committed and rerun the basic-task comparisons whose
# results are in docs/results/ and the README. Deterministic: the seeds reproduce the committed
# scores, returns and curves exactly (wall times differ). About 25 minutes for the experts (the
# acrobot's DAgger and TRPO take most of it); the Figure-2 block of the basic tasks (1, 4, 7,
# 10 trajectories, 10 seeds) is scripts/figure2.sh 2.
#
#   scripts/reproduce-basic.sh            # writes experts/ and docs/results/
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p compare
for task in cartpole double-pendulum mountain-car cartpole-swingup acrobot; do
    rm -rf "experts/$task"
    target/release/compare expert --task "$task"
done
rm -rf docs/results/figure2/{cartpole,double-pendulum,mountain-car,cartpole-swingup,acrobot}
scripts/figure2.sh 2
# The README's acrobot measurements (GAIL with 2 reward updates; GAIL and EB-GAIL with 10M
# steps).
rm -rf docs/results/experiments/acrobot-gail-2-updates
target/release/compare --task acrobot --learners gail --set gail.adversarial.reward_updates=2 \
    --out docs/results/experiments/acrobot-gail-2-updates
rm -rf docs/results/experiments/acrobot-10m
target/release/compare --task acrobot --learners gail,ebgail --budget 10000000 \
    --out docs/results/experiments/acrobot-10m
