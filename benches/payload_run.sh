#!/usr/bin/env bash
# `pardyn run` of many payload variants against one (issue 13).
#
#     benches/payload_run.sh [THREADS] [ROUNDS]
#
# Times the envelope-only run of workloads/payload-sweep.toml's study (100
# payloads of the seed hexapod, 0 to 0.5 kg) over a grid of 2,893,401
# poses, and of the same with one payload (the heaviest), interleaved over
# ROUNDS rounds (default 5) on THREADS threads (default 1), and prints each
# run's median wall time and their ratio (target: at most 2). Build first:
# cargo build --release.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
threads=${1:-1}
rounds=${2:-5}
bin=$root/target/release/pardyn
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
study() { # NAME LOWEST_MASS STEPS
    cat > "$scratch/$1.toml" <<TOML
name = "$1"
robot = "$root/workloads/robots/seed.toml"
[output]
workspace = false
[payload_range]
mass = [$2, 0.5]
steps = $3
com = [0.0, 0.0, 0.02]
gyration = [0.05, 0.05, 0.05]
[[workspaces]]
name = "around-home"
x = [-0.15, 0.15, 51]
y = [-0.15, 0.15, 51]
z = [0.45, 0.65, 41]
roll = [-0.1, 0.1, 3]
pitch = [-0.1, 0.1, 3]
yaw = [-0.2, 0.2, 3]
[[workspaces.loads]]
name = "static"
kind = "static"
TOML
}
study many 0.0 100
study one 0.5 1
time_run() {
    local start end
    start=$(date +%s.%N)
    "$bin" run "$1" --out "$scratch/out" -q -j "$threads" > /dev/null
    end=$(date +%s.%N)
    awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}'
}
many=() single=()
for _ in $(seq "$rounds"); do
    many+=("$(time_run "$scratch/many.toml")")
    single+=("$(time_run "$scratch/one.toml")")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
m=$(median "${many[@]}")
s=$(median "${single[@]}")
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $threads thread(s), $rounds rounds"
echo "100 variants: $m s (median); one variant: $s s; ratio $(awk -v a="$m" -v b="$s" 'BEGIN {printf "%.2f", a / b}') (target <= 2)"
