#!/usr/bin/env bash
# The Slurm job array of examples/slurm on a single-node cluster on loopback: a 4-task array of
# `vibrobot sweep --shard`, the merge step after it (afterok), and the merged file compared byte
# for byte with a local run of the same sweep. Needs the Debian packages slurmctld, slurmd,
# slurm-client and munge (.ci/run installs them) and root; usage: slurm-test.sh VIBROBOT_BINARY
set -euo pipefail
cd "$(dirname "$0")/.."

vibrobot=$(realpath "${1:?usage: slurm-test.sh VIBROBOT_BINARY}")
work=$(mktemp -d)
cluster="$work/cluster"
trap 'examples/slurm/local-cluster.sh stop "$cluster"; rm -rf "$work"' EXIT

eval "$(examples/slurm/local-cluster.sh start "$cluster")"
grid="--grid omega=10:60:12 --grid F=50:300:5"
mkdir -p "$work/parts" "$work/logs"
export VIBROBOT="$vibrobot" VIBROBOT_GRID="$grid" VIBROBOT_T_END=2 \
    VIBROBOT_PARTS="$work/parts" VIBROBOT_OUT="$work/merged.csv" VIBROBOT_PLOT=
# Four tasks of one CPU each on this node, instead of the script's sixteen of four.
array=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --chdir="$work" \
    --output="$work/logs/sweep-%A_%a.out" examples/slurm/sweep-array.sbatch)
merge=$(sbatch --parsable --dependency=afterok:"$array" --chdir="$work" \
    --output="$work/logs/merge-%j.out" examples/slurm/merge.sbatch)
for _ in $(seq 1 240); do
    [[ -z $(squeue -h -j "$array,$merge" 2>/dev/null) ]] && break
    sleep 0.5
done
if [[ ! -s $work/merged.csv ]]; then
    echo "slurm: no merged result; job logs:" >&2
    tail -n 20 "$work"/logs/* >&2 || true
    squeue >&2 || true
    exit 1
fi
parts=$(find "$work/parts" -name 'map-*.csv' | wc -l)
# shellcheck disable=SC2086 # grid is several words
"$vibrobot" sweep $grid --t-end 2 --out "$work/local.csv" 2>/dev/null
if [[ $parts -eq 4 ]] && cmp -s "$work/merged.csv" "$work/local.csv"; then
    rows=$(($(wc -l <"$work/local.csv") - 1))
    echo "slurm: a $parts-task job array and its merge wrote the local sweep's $rows rows byte for byte"
    echo "slurm: 1 passed, 0 failed"
else
    echo "slurm: $parts parts (expected 4), or the merged result differs from the local sweep" >&2
    diff "$work/merged.csv" "$work/local.csv" | head >&2
    echo "slurm: 0 passed, 1 failed"
    exit 1
fi
