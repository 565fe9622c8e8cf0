#!/usr/bin/env bash
# Mutation testing of the math files with cargo-mutants (docs/testing.md, "Mutation testing",
# gives the counts and which missed mutants are equivalent).
#
#   scripts/mutants.sh [FILE...]
#
# FILE defaults to every file of the issue: the four TRPO files, the adversarial driver,
# EB-GAIL, GAIL and GCL. Each file's mutants are built and tested one at a time against the
# unit tests of the crate that owns it (`cargo test -p CRATE --lib`: the crates' learning tests
# take minutes per mutant on a busy machine), with a per-mutant timeout, at nice 10.
#
# The mutants are made in a scratch copy of the committed tree (`git archive HEAD`, so
# uncommitted edits are not tested and the work tree is never mutated) with a copy of this
# tree's target/ (mtimes kept, so the dependencies are not rebuilt); cargo-mutants runs there
# with --in-place. Results: $MUTANTS_OUT/NAME/mutants.out/{caught,missed,timeout,unviable}.txt
# and outcomes.json, NAME being the file's path with / as -. MUTANTS_OUT defaults to
# /tmp/mutants-out; MUTANTS_TIMEOUT (seconds per mutant's tests, default 120); MUTANTS_NICE
# (default 10). `--lib` goes to
# every cargo call, so that only the library's unit-test binary is built per mutant.
set -euo pipefail
cd "$(dirname "$0")/.."
unset RUST_BACKTRACE

version=27.1.0
if ! cargo mutants --version 2>/dev/null | grep -q "$version"; then
    cargo install cargo-mutants --locked --version "$version"
fi

files=("$@")
if [ ${#files[@]} -eq 0 ]; then
    files=(
        crates/trpo/src/gae.rs
        crates/trpo/src/cg.rs
        crates/trpo/src/line_search.rs
        crates/trpo/src/update.rs
        crates/imitation/src/adversarial.rs
        crates/ebgail/src/lib.rs
        baselines/gail/src/lib.rs
        baselines/gcl/src/lib.rs
    )
fi
out=${MUTANTS_OUT:-/tmp/mutants-out}
timeout=${MUTANTS_TIMEOUT:-120}
# MUTANTS_ITERATE=1 skips the mutants an earlier run into the same $out caught (a stopped run
# resumes; a run after new tests retries only what was missed).
iterate=""
if [ "${MUTANTS_ITERATE:-0}" = 1 ]; then
    iterate=--iterate
fi
mkdir -p "$out" # cargo-mutants creates the file's folder, not its parent

scratch=$(mktemp -d /tmp/ebgail-mutants.XXXXXX)
trap 'rm -rf "$scratch"' EXIT
git archive HEAD | tar -x -C "$scratch"
if [ -d target/debug ]; then
    # Only the test profile's artefacts: the mutants are never built in release.
    mkdir -p "$scratch/target"
    cp -a target/debug "$scratch/target/debug"
fi

for file in "${files[@]}"; do
    case "$file" in
        crates/*/src/*) package=$(echo "$file" | cut -d/ -f2) ;;
        baselines/*/src/*) package=$(echo "$file" | cut -d/ -f2) ;;
        *) echo "no package for $file" >&2; exit 2 ;;
    esac
    name=${file//\//-}
    echo "== $file (package $package) -> $out/$name"
    # cargo-mutants exits 2 when some mutants were missed and 3 on timeouts: the counts are the
    # result, not a failure of the script.
    (cd "$scratch" && nice -n "${MUTANTS_NICE:-10}" cargo mutants --in-place -d "$scratch" -p "$package" \
        -f "$file" --test-package "$package" --timeout "$timeout" --build-timeout 600 \
        -o "$out/$name" --cargo-arg=--lib $iterate) || true
done
