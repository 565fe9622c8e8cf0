#!/usr/bin/env bash
# Retrain the basic-task experts that are committed and rerun the comparison whose results are
# in docs/results/ and the README. Deterministic: the same seed and thread count reproduce the
# committed files bit for bit. About 25 minutes for the experts (the acrobot's DAgger and TRPO
# take most of it) and about 1.5 hours for the sweeps on 2 cores (the acrobot runs 3M steps per run).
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
