#!/usr/bin/env bash
# Fuzz every input parser (fuzz/README.md) for FUZZ_SECONDS seconds each (default 30), from the
# committed corpus in fuzz/corpus/<target>/, which the run grows. Fails if any target crashes
# (a panic, a hang past 10 s, memory past 2 GiB); the input that did is kept in
# fuzz/artifacts/<target>/ and the command to replay it is printed. Per target it prints the
# inputs run, their rate, and the corpus size.
#
#   bash scripts/fuzz.sh                         # 30 s per target
#   FUZZ_SECONDS=3600 bash scripts/fuzz.sh       # a long run
#   FUZZ_TOOLCHAIN=stable bash scripts/fuzz.sh   # CI's toolchain, where nightly is installed
#
# The toolchain: FUZZ_TOOLCHAIN where set, else nightly where rustup has one, else stable (CI
# has stable only). cargo-fuzz passes `-Zsanitizer=address`, which only nightly takes; any
# other toolchain builds with RUSTC_BOOTSTRAP=1, which lets a stable compiler take it.
# AddressSanitizer works there too: its runtime ships with the standard library of
# x86_64-unknown-linux-gnu (librustc-stable_rt.asan.a), so both paths build with cargo-fuzz's
# default `--sanitizer address`. FUZZ_SANITIZER overrides it (`none` where a target has no
# runtime: faster, but an out-of-bounds access in unsafe code goes unseen).
#
# Installs cargo-fuzz (`cargo install cargo-fuzz --locked`) if missing. Writes only under
# fuzz/ (target/ for the build, or CARGO_TARGET_DIR; corpus/ and artifacts/), the system's
# temporary directory (a log per target) and cargo's home (the install).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"

seconds=${FUZZ_SECONDS:-30}
sanitizer=${FUZZ_SANITIZER:-address}
targets=(scenario_toml schedule_toml set_arg grid_arg vary_arg constraint_arg)

start=$SECONDS
if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "scripts/fuzz.sh: installing cargo-fuzz"
    cargo install cargo-fuzz --locked
    echo "scripts/fuzz.sh: installed cargo-fuzz in $((SECONDS - start)) s"
fi

toolchain=${FUZZ_TOOLCHAIN:-}
if [[ -z $toolchain ]]; then
    if rustup toolchain list | grep -q '^nightly'; then
        toolchain=nightly
    else
        toolchain=stable
    fi
fi
bootstrap=
if [[ $toolchain != nightly* ]]; then
    # A stable compiler that takes nightly's flags: what cargo-fuzz needs on CI, which has no
    # nightly. Set after the install, which needs no such thing.
    export RUSTC_BOOTSTRAP=1
    bootstrap="RUSTC_BOOTSTRAP=1 "
fi
echo "scripts/fuzz.sh: toolchain $toolchain (${bootstrap}$(rustc "+$toolchain" --version))," \
    "sanitizer $sanitizer"

fuzz() {
    cargo "+$toolchain" fuzz "$1" --sanitizer "$sanitizer" "${@:2}"
}

build_start=$SECONDS
fuzz build
echo "scripts/fuzz.sh: built the targets in $((SECONDS - build_start)) s"

failed=()
for target in "${targets[@]}"; do
    case $target in
        *_toml) dict=dicts/toml.dict ;;
        *) dict=dicts/args.dict ;;
    esac
    mkdir -p "corpus/$target"
    log=$(mktemp)
    status=ok
    if ! fuzz run "$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -dict="$dict" -print_final_stats=1 >"$log" 2>&1; then
        status=CRASH
        failed+=("$target")
        grep -A3 "panicked at" "$log" | head -n 20 || true
        tail -n 30 "$log"
        artifact=$(grep -o 'artifacts/[^ ]*' "$log" | tail -n 1 || true)
        echo "replay: (cd fuzz && ${bootstrap}cargo +$toolchain fuzz run --sanitizer $sanitizer" \
            "$target ${artifact:-artifacts/$target/...})"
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
