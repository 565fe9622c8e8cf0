#!/usr/bin/env bash
# Submits a comparison grid to Slurm as an array of shards plus a dependent report job.
#
#   scripts/slurm/submit.sh SHARDS OUT [comparison flags...]
#   scripts/slurm/submit.sh 64 results/figure2 --task all --seeds 10
#
# Sizing: `compare plan ... --format count` gives N runs; more shards than runs leaves shards
# idle, and the grid cannot finish sooner than its longest single run (see
# docs/cluster.md). Each array task asks for 2 CPUs (the runs use both for rollouts).
# QUEUE=1 makes the array a work queue (each task takes the next unclaimed run of the whole
# grid; scripts/slurm/array.sbatch): `QUEUE=1 scripts/slurm/submit.sh 64 results/figure2 ...`.
# Resubmitting after failures: rerun this script with the same arguments (every finished run
# is skipped, so shards that had finished exit at once), or resubmit only the failed indices
# with the original shard count, which the array script then uses instead of the new array's
# size: `sbatch --array=3,17 --export=ALL,SHARDS=64 scripts/slurm/array.sbatch FLAGS --out OUT`.
set -euo pipefail
cd "$(dirname "$0")/../.."
shards="${1:?usage: submit.sh SHARDS OUT [flags]}"; out="${2:?usage: submit.sh SHARDS OUT [flags]}"; shift 2
cargo build --release -p compare
runs=$(target/release/compare plan "$@" --out "$out" --format count)
echo "$runs runs in $shards shards"
mkdir -p "$out"
array=$(sbatch --parsable --array="0-$((shards - 1))" scripts/slurm/array.sbatch "$@" --out "$out")
# A queue's runs are done once its tasks have ended, however each ended (its failed tasks'
# runs went to the others); shards' only once every one of them succeeded.
after=afterok
if [ "${QUEUE:-0}" = 1 ]; then
  after=afterany
fi
report=$(sbatch --parsable --dependency="$after:$array" scripts/slurm/report.sbatch "$out")
echo "array job $array, report job $report (after the array tasks: $after)"
