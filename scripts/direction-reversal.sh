#!/usr/bin/env bash
# The direction-reversal study of docs/direction-reversal.md: the speed map of the damped
# two-sided robot over (omega, delta2) and the fastest forward designs of it and of the paper's
# robot under a 0.1 m stroke limit. Writes docs/direction-reversal/; about a second of runs.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p vibrobot-cli
V=target/release/vibrobot
OUT=docs/direction-reversal
mkdir -p "$OUT"
DAMPED=(--set mu=1 --set mu1=10 --t-end 10)
STROKE=(--constraint "max_rel_disp<=0.1" --constraint "min_rel_disp>=-0.1")
"$V" sweep --model two-sided "${DAMPED[@]}" --set mu2=10 \
    --grid omega=10:60:51 --grid delta2=0.01:0.08:29 \
    --out "$OUT/map.csv" --plot "$OUT/map.png" --plot-field steady_speed
"$V" optimize --model two-sided "${DAMPED[@]}" --set mu2=10 \
    --vary omega=10:60 --vary F=1:300 --vary delta2=0.01:0.08 "${STROKE[@]}" \
    --budget 800 --json > "$OUT/best-two-sided.json"
"$V" optimize --model paper "${DAMPED[@]}" \
    --vary omega=10:60 --vary F=1:300 "${STROKE[@]}" \
    --budget 800 --json > "$OUT/best-paper.json"
