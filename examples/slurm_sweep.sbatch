#!/bin/bash
# A skycell sweep as a Slurm job array: array task I runs shard I of N.
#
#   sbatch --array=0-7 examples/slurm_sweep.sbatch               # 8 shards
#   MANIFEST=my.toml OUT=/scratch/me/sweep sbatch --array=0-31 examples/slurm_sweep.sbatch
#   # then, once every task is done (or with --dependency=afterok:<job id>):
#   skycell aggregate /scratch/me/sweep --out /scratch/me/sweep/aggregate
#
# The shard logic is `skycell sweep`'s own (jobs with index % N == I), so any
# array size works; a preempted or failed task is simply resubmitted with the
# same index (finished jobs are skipped). OUT must be on a shared file system.
#SBATCH --job-name=skycell-sweep
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=skycell-sweep-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=0-<N-1> $0}"
MANIFEST="${MANIFEST:-examples/sweep.toml}"
OUT="${OUT:-runs/sweep}"
SKYCELL="${SKYCELL:-skycell}"
# One core per task unless asked for more.
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
# SLURM_ARRAY_TASK_COUNT is the array size (Slurm >= 18.08).
COUNT="${SLURM_ARRAY_TASK_COUNT:-$(( ${SLURM_ARRAY_TASK_MAX:-0} - ${SLURM_ARRAY_TASK_MIN:-0} + 1 ))}"
INDEX="$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} ))"
exec "$SKYCELL" sweep --quiet --manifest "$MANIFEST" --out "$OUT" --shard-index "$INDEX" --shard-count "$COUNT"
