#!/usr/bin/env bash
# Merges the shards of a grid into its summaries, tables and figures once every array task has
# succeeded (queued by submit.sh with --dependency=afterok:ARRAY_JOB). Lists missing runs.
#   sbatch --dependency=afterok:1234 scripts/slurm/report.sbatch results/figure2
#SBATCH --job-name=ebgail-report
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=slurm-report-%j.out
set -euo pipefail
compare="${COMPARE:-target/release/compare}"
exec "$compare" report "$@"
