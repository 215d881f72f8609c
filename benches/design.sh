#!/usr/bin/env bash
# Times design studies of the seed family against a plain run of the same
# number of grid poses, on 1 and 2 threads: how the time grows with the
# variants and with the poses, and what a variant costs beyond its duty.
#
#   benches/design.sh [PARDYN]      # default: target/release/pardyn
#
# Each study sweeps five parameters by Sobol points; each variant's duty is
# a box of P poses at rest (one static load). Prints wall seconds (median
# of 3) and nanoseconds per variant-pose.
set -euo pipefail
cd "$(dirname "$0")/.."
pardyn=$(realpath "${1:-target/release/pardyn}")
family=$(realpath workloads/families/seed.toml)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

study() { # variants, z steps (poses = 25 x 25 x z)
    cat <<TOML
name = "bench"
[design]
family = "$family"
sampling = "sobol"
variants = $1
[design.parameters]
base_radius = [0.40, 0.60]
platform_radius = [0.20, 0.35]
base_spacing = [10.0, 50.0]
platform_spacing = [10.0, 50.0]
home_height = [0.45, 0.65]
[[workspaces]]
name = "box"
x = [-0.05, 0.05, 25]
y = [-0.05, 0.05, 25]
z = [0.50, 0.58, $2]
[[workspaces.loads]]
name = "static"
kind = "static"
TOML
}

median3() { # command...: median wall seconds of 3 runs
    local t=()
    for _ in 1 2 3; do
        local s=$(date +%s.%N)
        "$@" >/dev/null
        t+=("$(awk -v a="$s" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')")
    done
    printf '%s\n' "${t[@]}" | sort -g | sed -n 2p
}

printf '%-34s %8s %12s %12s\n' "run" "threads" "wall s" "ns/var-pose"
for spec in "100 16" "300 16" "1000 16" "1000 2"; do
    set -- $spec
    variants=$1 z=$2 poses=$((625 * $2))
    study "$variants" "$z" >"$tmp/s.toml"
    for j in 1 2; do
        w=$(median3 "$pardyn" design "$tmp/s.toml" --out "$tmp/o" -q -j "$j" --no-plots)
        printf '%-34s %8s %12.3f %12.1f\n' "design $variants x $poses poses" "$j" "$w" \
            "$(awk -v w="$w" -v n="$((variants * poses))" 'BEGIN { print w * 1e9 / n }')"
    done
done
# The same number of poses as the 300-variant study, one robot, envelopes only.
sed -n '/^\[\[workspaces\]\]/,$p' <(study 1 4800) >"$tmp/w.body"
{ echo 'name = "plain"'; echo "robot = \"$(realpath workloads/robots/seed.toml)\""; cat "$tmp/w.body"; } >"$tmp/p.toml"
for j in 1 2; do
    w=$(median3 "$pardyn" run "$tmp/p.toml" --out "$tmp/p" -q -j "$j" --envelopes-only)
    printf '%-34s %8s %12.3f %12.1f\n' "plain sweep of 3 000 000 poses" "$j" "$w" \
        "$(awk -v w="$w" 'BEGIN { print w * 1e9 / 3000000 }')"
done
