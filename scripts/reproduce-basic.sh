#!/usr/bin/env bash
# Retrain the basic-task experts that are committed and rerun the comparison whose results are
# in docs/results/ and the README. Deterministic: the same seed and thread count reproduce the
# committed files bit for bit. About 2 minutes for the experts and 15 for the sweeps on 2 cores.
#
#   scripts/reproduce-basic.sh            # writes experts/ and docs/results/
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p compare
for task in cartpole double-pendulum mountain-car; do
    rm -rf "experts/$task"
    target/release/compare expert --task "$task"
done
for task in cartpole double-pendulum mountain-car; do
    rm -rf "docs/results/$task"
    target/release/compare --task "$task" --out "docs/results/$task"
done
