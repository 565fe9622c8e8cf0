#!/usr/bin/env bash
# Resume the run that takes more than one working session: the Ant comparison at the protocol
# (5 seeds x 4 learners x 5M steps; finished runs in docs/results/ant-protocol/runs/ are
# skipped), on both cores (results do not depend on the thread count). It can be killed at
# any time and rerun; only the run in flight is lost.
# (All twelve experts are committed; the Humanoid's, the other multi-session run, finished in
# session 4.)
#
#   scripts/resume-long-runs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p compare
target/release/compare --threads 2 --task ant --out docs/results/ant-protocol
