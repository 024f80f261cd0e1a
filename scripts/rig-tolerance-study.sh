#!/usr/bin/env bash
# Monte Carlo: does the rig's build tolerance separate the cuboid method from the TCP method?
# For each seed, simulates a small paper-cuboid dataset with the default error budget and again with a
# perfectly built rig (--rig-build-mm 0 --rig-build-deg 0), evaluates both unfiltered, and prints the
# pooled RMSE of cuboid and tcp against the paper and truth references, then the mean and standard
# deviation of (cuboid - tcp) over the seeds.
#
# usage: scripts/rig-tolerance-study.sh [BUILD_DIR] [SEEDS] [SETS]     (defaults: build, 8, 3)
set -euo pipefail
build=${1:-build}
seeds=${2:-8}
sets=${3:-3}
cli="$build/bin/rgbdcal"
[[ -x "$cli" ]] || { echo "no $cli: run 'make build' first" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Pooled RMSE of METHOD against REFERENCE in the unfiltered table that evaluate prints.
rmse() { awk -v m="$2" -v r="$3" '/filters off/ {off = 1} /filters on/ {off = 0}
  off && $1 == m && $2 == r && $3 == "pooled" {print $6}' "$1"; }

for budget in default perfect-rig; do
  flags=()
  [[ $budget == perfect-rig ]] && flags=(--rig-build-mm 0 --rig-build-deg 0)
  for seed in $(seq 1 "$seeds"); do
    data="$work/$budget-$seed"
    "$cli" --quiet simulate --scenario paper-cuboid --sets "$sets" --frames 1 --seed "$seed" \
      --out "$data" "${flags[@]}"
    "$cli" --quiet evaluate "$data" --filters off --methods tcp,cuboid --reference paper,truth \
      --out "$data-out" > "$data.txt"
    for ref in paper truth; do
      echo "$budget $seed $ref $(rmse "$data.txt" cuboid $ref) $(rmse "$data.txt" tcp $ref)"
    done
    rm -rf "$data"
  done
done | tee "$work/rows" | awk '{printf "%-12s seed %-3s %-6s cuboid %6.3f  tcp %6.3f mm\n", $1, $2, $3, $4, $5}'

echo
awk '{d = $4 - $5; k = $1 " vs " $3; n[k]++; s[k] += d; ss[k] += d * d; w[k] += (d > 0)}
  END {for (k in n) {m = s[k] / n[k]; sd = n[k] > 1 ? sqrt((ss[k] - n[k] * m * m) / (n[k] - 1)) : 0
    printf "%-24s cuboid - tcp = %+.3f +- %.3f mm (cuboid worse in %d of %d)\n", k, m, sd, w[k], n[k]}}' \
  "$work/rows" | sort
