#!/bin/bash
# One sweep shared by a Slurm job array: task I of N computes shard I/N of the grid and writes
# its part file; merge.sbatch joins the parts into the file a single run would write.
#
#   mkdir -p parts logs
#   jobid=$(sbatch --parsable examples/slurm/sweep-array.sbatch)
#   sbatch --dependency=afterok:$jobid examples/slurm/merge.sbatch
#
# A task stopped by its time limit (SIGTERM) keeps its finished points in
# parts/map-I.csv.journal; resubmitting the array resumes every task where it stopped
# (--resume computes only the missing points; a task without a journal starts afresh).
#SBATCH --job-name=vibrobot-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=logs/sweep-%A_%a.out
# Slurm sends SIGTERM at the time limit and SIGKILL 30 s later (KillWait); the sweep stops on
# SIGTERM after writing the points in flight.
set -euo pipefail

VIBROBOT=${VIBROBOT:-vibrobot}
# The grid, the simulated time and the parts' folder; sbatch passes the environment on, so
# `VIBROBOT_GRID="--grid omega=10:60:20" sbatch ...` runs a smaller map (scripts/slurm-test.sh).
GRID=${VIBROBOT_GRID:-"--grid omega=10:60:1000 --grid F=50:300:1000"}
PARTS=${VIBROBOT_PARTS:-parts}
# Shards are numbered from 0, like the array above (--array=0-15 gives 16 tasks).
SHARD="$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"

# shellcheck disable=SC2086 # GRID is several words
"$VIBROBOT" sweep \
    $GRID \
    --t-end "${VIBROBOT_T_END:-5}" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --shard "$SHARD" \
    --resume \
    --out "$PARTS/map-$SLURM_ARRAY_TASK_ID.csv"
