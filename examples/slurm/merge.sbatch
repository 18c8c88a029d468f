#!/bin/bash
# Join the parts written by sweep-array.sbatch. merge refuses (exit code 2, naming the shards)
# if a part is missing, incomplete, duplicated, or from another sweep.
#SBATCH --job-name=vibrobot-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=logs/merge-%j.out
set -euo pipefail

VIBROBOT=${VIBROBOT:-vibrobot}
# The parts' folder and the result (as in sweep-array.sbatch, from the environment);
# VIBROBOT_PLOT= (empty) draws nothing.
PARTS=${VIBROBOT_PARTS:-parts}
OUT=${VIBROBOT_OUT:-map.parquet}
PLOT=${VIBROBOT_PLOT-map.png}

"$VIBROBOT" merge "$PARTS"/map-*.csv --out "$OUT" ${PLOT:+--plot "$PLOT"}
