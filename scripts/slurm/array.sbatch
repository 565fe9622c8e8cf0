#!/usr/bin/env bash
# One shard of a comparison grid per Slurm array task. Every run is an independent,
# deterministic unit, and each shard writes only its own run files (atomic renames, temporary
# names unique to the process), so the shards may share one results directory on a network
# file system; a shard that is killed and resubmitted redoes only its unfinished runs.
#
# Submit through scripts/slurm/submit.sh, which sizes the array and queues the report job.
# By hand:
#   sbatch --array=0-63 scripts/slurm/array.sbatch --task all --seeds 10 --out results/figure2
# (arguments after the script are the comparison's flags; --shard and --threads are added).
#SBATCH --job-name=ebgail-grid
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run this as an array job (sbatch --array=0-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?}"
compare="${COMPARE:-target/release/compare}"
# SHARDS: the original array's size when only some of its indices are resubmitted.
# QUEUE=1: every task works through the whole grid instead of a fixed shard, taking the next
# run that no other task has claimed (compare claims each run while it trains it), so the
# array balances itself by cost and the runs of a task that fails are left to the tasks still
# running; SHARDS is then unused.
# STOP_BY: start no run that would not end within this much of the job's start (by its
# estimated CPU time), so that the time limit above kills no run in flight; keep it below
# --time by a margin, and resubmit to run what was passed over.
shard="$SLURM_ARRAY_TASK_ID/${SHARDS:-$SLURM_ARRAY_TASK_COUNT}"
if [ "${QUEUE:-0}" = 1 ]; then
  shard=0/1
fi
exec "$compare" "$@" --shard "$shard" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --stop-by "${STOP_BY:-22h}"
