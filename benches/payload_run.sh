#!/usr/bin/env bash
# `pardyn run` of many payload variants against one (issue 13).
#
#     benches/payload_run.sh [WORKLOAD.toml] [THREADS] [ROUNDS]
#
# Times the envelope-only run of WORKLOAD (default
# workloads/payload-sweep.toml: 100 payloads over a 2.9M-pose sweep) and of
# a copy with one payload (`steps = 1` in its `[payload_range]`, the
# heaviest mass), interleaved over ROUNDS rounds (default 5) on THREADS
# threads (default 1), and prints each run's median wall time and their
# ratio (target: at most 2). Build first: cargo build --release.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
workload=${1:-$root/workloads/payload-sweep.toml}
threads=${2:-1}
rounds=${3:-5}
bin=$root/target/release/pardyn
scratch=$(mktemp -d)
one=$(dirname "$workload")/.payload-run-one-$$.toml
trap 'rm -rf "$scratch" "$one"' EXIT
# One variant: the range's upper mass alone.
sed -E 's/^steps = [0-9]+/steps = 1/; s/^mass = \[[^,]+, *([^]]+)\]/mass = [\1, \1]/' "$workload" > "$one"
grep -q '^steps = 1$' "$one" || { echo "$workload: no [payload_range] steps to set" >&2; exit 1; }
time_run() {
    local start end
    start=$(date +%s.%N)
    "$bin" run "$1" --out "$scratch/out" -q -j "$threads" > /dev/null
    end=$(date +%s.%N)
    awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}' 
}
many=() single=()
for _ in $(seq "$rounds"); do
    many+=("$(time_run "$workload")")
    single+=("$(time_run "$one")")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
m=$(median "${many[@]}")
s=$(median "${single[@]}")
variants=$(grep -E '^steps = ' "$workload" | head -1 | sed 's/steps = //')
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $threads thread(s), $rounds rounds"
echo "$variants variants: $m s (median); one variant: $s s; ratio $(awk -v a="$m" -v b="$s" 'BEGIN {printf "%.2f", a / b}') (target <= 2)"
