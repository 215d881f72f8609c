#!/usr/bin/env bash
# Smoke run of every fuzz target: builds them, then fuzzes each for
# ${FUZZ_SECONDS:-30} s on one core, starting from a temporary copy of its
# seed corpus (corpus/<target>/ is never written). Exits non-zero as soon as
# a target crashes; the crashing input is in artifacts/<target>/.
#
#   fuzz/smoke.sh                       # 30 s per target
#   FUZZ_SECONDS=300 fuzz/smoke.sh      # longer
#   FUZZ_TARGETS="kernel" fuzz/smoke.sh # some targets only
#   FUZZ_TOOLCHAIN=stable RUSTC_BOOTSTRAP=1 fuzz/smoke.sh   # no nightly
#   FUZZ_SANITIZER=none fuzz/smoke.sh   # faster, no AddressSanitizer
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and a nightly toolchain;
# see docs/fuzzing.md.
set -euo pipefail

cd "$(dirname "$0")"
seconds=${FUZZ_SECONDS:-30}
toolchain=${FUZZ_TOOLCHAIN:-nightly}
targets=${FUZZ_TARGETS:-robot_parser workload_parser kernel state_reader}
sanitizer=()
if [[ -n ${FUZZ_SANITIZER:-} ]]; then
    sanitizer=(--sanitizer "$FUZZ_SANITIZER")
fi
export CARGO_BUILD_JOBS=${CARGO_BUILD_JOBS:-1}

max_len() {
    case $1 in
        kernel) echo 192 ;;  # 24 little-endian f64
        *) echo 4096 ;;
    esac
}

work=$(mktemp -d "${TMPDIR:-/tmp}/pardyn-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT

cargo "+$toolchain" fuzz build "${sanitizer[@]}"
for target in $targets; do
    if [[ -d regressions/$target ]]; then
        echo "== $target: the regression inputs"
        cargo "+$toolchain" fuzz run "${sanitizer[@]}" "$target" regressions/"$target"/* -- \
            -timeout=60 -rss_limit_mb=2048 2>"$work/$target-regressions.log" || {
            tail -n 60 "$work/$target-regressions.log" >&2
            echo "FAIL: $target on fuzz/regressions/$target/" >&2
            exit 1
        }
    fi
    echo "== $target: ${seconds} s"
    mkdir -p "$work/$target"
    cp corpus/"$target"/* "$work/$target"/
    if ! cargo "+$toolchain" fuzz run "${sanitizer[@]}" "$target" "$work/$target" -- \
        -max_total_time="$seconds" -max_len="$(max_len "$target")" -timeout=10 \
        -rss_limit_mb=2048 -print_final_stats=1 2>"$work/$target.log"; then
        tail -n 60 "$work/$target.log" >&2
        echo "FAIL: $target crashed; the input is in fuzz/artifacts/$target/" >&2
        exit 1
    fi
    grep -E '^stat::(number_of_executed_units|average_exec_per_sec)' "$work/$target.log" || true
done
echo "OK: no crash in $targets"
