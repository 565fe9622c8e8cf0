#!/usr/bin/env bash
# Retrain the basic-task experts that are committed and rerun the comparison whose results are
# in docs/results/ and the README. Deterministic: the seeds reproduce the committed scores,
# returns and curves exactly (wall times differ). About 25 minutes for the experts (the acrobot's DAgger and TRPO
# take most of it) and about 3 hours for the sweeps on 2 cores (the acrobot runs 3M steps per run).
#
#   scripts/reproduce-basic.sh            # writes experts/ and docs/results/
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p compare
for task in cartpole double-pendulum mountain-car cartpole-swingup acrobot; do
    rm -rf "experts/$task"
    target/release/compare expert --task "$task"
done
for task in cartpole double-pendulum mountain-car cartpole-swingup acrobot; do
    rm -rf "docs/results/$task"
    target/release/compare --task "$task" --out "docs/results/$task"
done
# The README's one-trajectory table and its acrobot measurements (GAIL with 2 reward
# updates; GAIL and EB-GAIL with 10M steps).
for task in cartpole double-pendulum mountain-car cartpole-swingup; do
    rm -rf "docs/results/$task-1-trajectory"
    target/release/compare --task "$task" --trajectories 1 --out "docs/results/$task-1-trajectory"
done
rm -rf docs/results/acrobot-gail-2-updates
target/release/compare --task acrobot --learners gail --set gail.adversarial.reward_updates=2 \
    --out docs/results/acrobot-gail-2-updates
rm -rf docs/results/acrobot-10m
target/release/compare --task acrobot --learners gail,ebgail --budget 10000000 \
    --out docs/results/acrobot-10m
