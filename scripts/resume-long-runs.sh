#!/usr/bin/env bash
# Resume the runs that take more than one working session, one thread each, on a 2-core
# machine: the Ant comparison at the protocol (5 seeds x 4 learners x 5M steps; finished runs in
# docs/results/ant-protocol/runs/ are skipped) and the full Humanoid expert (checkpointed every
# iteration in experts/humanoid/checkpoint.json). Both can be killed at any time and rerun.
#
#   scripts/resume-long-runs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p compare
target/release/compare --threads 1 --task ant --out docs/results/ant-protocol &
target/release/compare --threads 1 expert --task humanoid --iterations 1000 &
wait
