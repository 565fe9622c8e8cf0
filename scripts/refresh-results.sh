#!/usr/bin/env bash
# Brings every generated result file up to date with the run files on disk, so that finished
# runs can be committed with their tables: Figure 2's report (tables, sheets, claims, verdict),
# each 25M-step budget study's report, docs/results/progress.md and the README's aggregate and
# verdict blocks; with BIN_MUJOCO (a compare built with `--features mujoco`), the MuJoCo
# panels' reports and their combined one too (scripts/mujoco-report.sh), and in any case the
# table of the tasks run on both engines (docs/results/engines.md).
# `crates/compare/tests/committed_results.rs` fails on a commit that skipped this. Runs in
# flight are not touched (their files do not exist until they finish), so it may run beside a
# sweep; a run that finishes while the reports are written makes it write them again, so that
# they count every run file on disk when it returns. With --stage it then stages exactly those
# run files and the reports (nothing that finished after), ready to commit beside the queue.
#
#   scripts/refresh-results.sh [--stage]   # uses target/release/compare (built) or $BIN
set -euo pipefail
cd "$(dirname "$0")/.."
stage=false
case "${1:-}" in
  "") ;;
  --stage) stage=true ;;
  *) echo "refresh-results.sh: unknown argument '$1' (the only one is --stage)" >&2; exit 2 ;;
esac
source scripts/compare-binary.sh
bin="$(compare_binary)"

finished_runs() { find docs/results -path '*/runs/*.json' | LC_ALL=C sort; }

write_reports() {
  # The grid stands for the protocol: runs at a budget a task no longer sets wait for a rerun.
  "$bin" report docs/results/figure2 --protocol-budgets > /dev/null
  for study in docs/results/experiments/*-25m; do
    if compgen -G "$study/trajectories-*/runs/*.json" > /dev/null; then
      "$bin" report "$study" > /dev/null
    fi
  done
  # The MuJoCo panels need a compare built with MuJoCo: $BIN_MUJOCO (progress.py prices the
  # queue's panels with it too); without it they are left as they are.
  if [ -n "${BIN_MUJOCO:-}" ]; then
    scripts/mujoco-report.sh "$BIN_MUJOCO"
  fi
  # The engines side by side, from the summaries just written (rapier's and MuJoCo's alike).
  python3 scripts/engines-side-by-side.py > /dev/null
  # The rapier grid's plan: a binary built with MuJoCo would count its tasks in the grid.
  BIN="$bin" python3 scripts/progress.py > /dev/null
  python3 scripts/update-readme-table.py
}

while true; do
  counted="$(finished_runs)"
  write_reports
  [ "$counted" = "$(finished_runs)" ] && break
  echo "refresh-results.sh: a run finished while the reports were written; writing them again" >&2
done
if $stage; then
  # (git refuses an empty pathspec: a tree without finished runs stages the reports alone)
  if [ -n "$counted" ]; then printf '%s\n' "$counted" | git add --pathspec-from-file=-; fi
  git add -A -- README.md docs/results ':(exclude,glob)docs/results/**/runs/**'
fi
git status --short -- docs/results README.md | grep -v '/runs/' || true
