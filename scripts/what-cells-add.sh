#!/usr/bin/env bash
# What a part of the grid adds to the verdict, measured on tasks that have it: the grid's report
# on those tasks as they are, and again with that part's run files taken out. Both reports are
# written to a scratch folder and their verdicts (and per-task claims) printed one after the
# other; nothing under docs/ is touched.
#
#   scripts/what-cells-add.sh middle-sizes   # GCL's, GAIL's and EB-GAIL's runs at every size
#                                            # but each task's smallest and largest (BC keeps
#                                            # every size: its score is the one that moves
#                                            # with the data); the basic tasks
#   scripts/what-cells-add.sh late-seeds     # every learner's seeds 5-9; the basic tasks
#   scripts/what-cells-add.sh middle-late-seeds  # GCL's, GAIL's and EB-GAIL's seeds 5-9 at the
#                                            # middle sizes only: the ends keep 10 seeds, the
#                                            # middle 5 (three quarters of the runs); basic tasks
#   TASKS=hopper scripts/what-cells-add.sh middle-sizes    # other tasks
set -euo pipefail
cd "$(dirname "$0")/.."
part="${1:?usage: scripts/what-cells-add.sh middle-sizes|late-seeds|middle-late-seeds}"
case "$part" in
  middle-sizes | late-seeds | middle-late-seeds)
    default=cartpole,cartpole-swingup,mountain-car,acrobot,double-pendulum ;;
  *) echo "unknown part $part: middle-sizes, late-seeds or middle-late-seeds" >&2; exit 2 ;;
esac
source scripts/compare-binary.sh
bin="$(compare_binary)"
tasks="${TASKS:-$default}"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
IFS=, read -r -a list <<< "$tasks"
mkdir -p "$scratch/all" "$scratch/without"
# The middle sizes' runs taken out: all of them, or their seeds 5-9.
if [ "$part" = middle-sizes ]; then seeds='*'; else seeds='[5-9]'; fi
for t in "${list[@]}"; do
  cp -r "docs/results/figure2/$t" "$scratch/all/$t"
  cp -r "docs/results/figure2/$t" "$scratch/without/$t"
  if [ "$part" = late-seeds ]; then
    rm -f "$scratch/without/$t"/trajectories-*/runs/*-seed[5-9].json
    continue
  fi
  mapfile -t sizes < <(ls "$scratch/without/$t" | sed -n 's/^trajectories-//p' | sort -n)
  for ((k = 1; k + 1 < ${#sizes[@]}; k++)); do
    # $seeds stays unquoted: it is a glob over the run files
    rm -f "$scratch/without/$t/trajectories-${sizes[$k]}"/runs/{gcl,gail,ebgail}-seed$seeds.json
  done
done
for grid in all without; do
  "$bin" report "$scratch/$grid" --protocol-budgets > "$scratch/$grid.log" 2>&1 \
    || { cat "$scratch/$grid.log" >&2; exit 1; }
done
claims() { sed -n '/^| task/,/^$/p' "$1/claims.md" | head -n -1; }
echo "== the grid as it is ($tasks)"
cat "$scratch/all/verdict.md"
claims "$scratch/all"
echo
echo "== without the $part"
cat "$scratch/without/verdict.md"
claims "$scratch/without"
