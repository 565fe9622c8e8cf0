#!/usr/bin/env bash
# The loaders' property tests at many cases (docs/testing.md gives the measured figures).
#
#   scripts/proptest-long.sh [TOTAL_CASES]
#
# TOTAL_CASES (default 1,000,000) is the total over the 14 properties, split evenly: 7 in
# crates/imitation/tests/loader_proptests.rs (4 for demos.npz, 2 for policy.json, 1 for
# meta.json), 2 in crates/experts/src/checkpoint.rs (checkpoint.json), 3 in
# crates/compare/tests/run_file_props.rs (the sweep's run files) and 2 in
# crates/compare/tests/checkpoint_props.rs (a run's checkpoint; about 36 ms a case, as each
# resumed one trains two cart-pole iterations). CI runs the same properties
# at 48 cases each. The dev profile on purpose: its overflow checks make an unchecked size
# computation a failing case instead of a silent wrap. A failure prints its shrunk input and
# is saved to the property's .proptest-regressions file, which every later run replays first.
set -euo pipefail
cd "$(dirname "$0")/.."

total=${1:-1000000}
properties=14
export PROPTEST_CASES=$(( (total + properties - 1) / properties ))
unset RUST_BACKTRACE

packages=(-p nn -p imitation -p experts -p compare)
cargo test "${packages[@]}" --no-run
echo "== $PROPTEST_CASES cases per property, $(( PROPTEST_CASES * properties )) in total"
start=$(date +%s)
cargo test "${packages[@]}" --test loader_proptests
cargo test "${packages[@]}" --lib checkpoint::proptests
cargo test "${packages[@]}" --test run_file_props
cargo test "${packages[@]}" --test checkpoint_props
echo "== $(( PROPTEST_CASES * properties )) cases passed in $(( $(date +%s) - start )) s"
