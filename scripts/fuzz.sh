#!/usr/bin/env bash
# Fuzz every input parser (fuzz/README.md) for FUZZ_SECONDS seconds each (default 30), from the
# committed corpus in fuzz/corpus/<target>/, which the run grows. Fails if any target crashes
# (a panic, a hang past 10 s, memory past 2 GiB); the input that did is kept in
# fuzz/artifacts/<target>/ and the command to replay it is printed. Per target it prints the
# inputs run, their rate, and the corpus size.
#
#   bash scripts/fuzz.sh                      # 30 s per target
#   FUZZ_SECONDS=3600 bash scripts/fuzz.sh    # a long run
#
# Needs the nightly toolchain (the sanitizer flags of cargo-fuzz); installs cargo-fuzz if
# missing. Builds into fuzz/target (or CARGO_TARGET_DIR).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"

seconds=${FUZZ_SECONDS:-30}
targets=(scenario_toml schedule_toml set_arg grid_arg vary_arg constraint_arg)

if ! rustup toolchain list | grep -q nightly; then
    echo "scripts/fuzz.sh: no nightly toolchain: cargo-fuzz builds the targets with nightly's" \
        "sanitizer flags (rustup toolchain install nightly)" >&2
    exit 1
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "scripts/fuzz.sh: installing cargo-fuzz"
    cargo install cargo-fuzz --locked
fi

start=$SECONDS
cargo +nightly fuzz build
echo "scripts/fuzz.sh: built the targets in $((SECONDS - start)) s"

failed=()
for target in "${targets[@]}"; do
    case $target in
        *_toml) dict=dicts/toml.dict ;;
        *) dict=dicts/args.dict ;;
    esac
    mkdir -p "corpus/$target"
    log=$(mktemp)
    status=ok
    if ! cargo +nightly fuzz run "$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -dict="$dict" -print_final_stats=1 >"$log" 2>&1; then
        status=CRASH
        failed+=("$target")
        grep -A3 "panicked at" "$log" | head -n 20 || true
        tail -n 30 "$log"
        artifact=$(grep -o 'artifacts/[^ ]*' "$log" | tail -n 1 || true)
        echo "replay: (cd fuzz && cargo +nightly fuzz run $target ${artifact:-artifacts/$target/...})"
    fi
    execs=$(awk '/stat::number_of_executed_units/ {print $2}' "$log")
    rate=$(awk '/stat::average_exec_per_sec/ {print $2}' "$log")
    files=$(find "corpus/$target" -type f | wc -l)
    printf '%-15s %-5s %12s execs %8s execs/s %6s corpus files\n' \
        "$target" "$status" "${execs:-?}" "${rate:-?}" "$files"
    rm -f "$log"
done

echo "scripts/fuzz.sh: ${#targets[@]} targets, ${seconds} s each, $((SECONDS - start)) s in all"
if ((${#failed[@]})); then
    echo "scripts/fuzz.sh: crashed: ${failed[*]}" >&2
    exit 1
fi
