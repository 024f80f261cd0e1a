#!/usr/bin/env bash
# Monte Carlo: is the pose error `evaluate` expects at each view's board corners (from the error
# budget in rgbdcal.yaml, no truth needed) the error the methods make? Per rig (paper-cuboid,
# paper-double-sided), per budget and per seed, a small dataset is simulated (the simulator writes
# the sigmas it drew from into rgbdcal.yaml) and evaluated with the filters on by tcp, the rig chain
# and bundle. Prints per run each method's actual and expected RMS at the corners; then per rig and
# budget, for each method, the RMS over the seeds of the actual error against the expected one (1 is
# calibrated; above 1 the expectation is too small), and how often the method expected best was
# the best.
#
# One seed is one draw of what its sets share (the hand-eye's error, the rig's build), so a single
# run's ratio scatters widely; the ratio over many seeds is the check.
#
# Budgets: default (the simulator's: an ABB-class arm, the hand-eye not calibrated but stated with
# its error) and cobot (an arm of 1 mm and 0.1 deg per axis).
#
# usage: scripts/expected-accuracy-study.sh [BUILD_DIR] [SEEDS] [SETS]   (defaults: build, 12, 3)
set -euo pipefail
build=${1:-build}
seeds=${2:-12}
sets=${3:-3}
cli="$build/bin/rgbdcal"
[[ -x "$cli" ]] || { echo "no $cli: run 'make build' first" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# From the tables evaluate prints: METHOD's actual RMS at the corners, and its expected one.
actual() { awk -v m="$2" '$0 ~ "pose error vs truth, " m " " {
  for (i = 1; i <= NF; ++i) if ($i == "corners") print $(i + 1)}' "$1"; }
expected() { awk -v m="$2" '/expected at its board.s corners/ {
  for (i = 1; i <= NF; ++i) if ($i == m) print $(i + 1)}' "$1"; }

for scenario in paper-cuboid paper-double-sided; do
  rig=${scenario#paper-}
  for budget in default cobot; do
    flags=()
    [[ $budget == cobot ]] && flags=(--robot-accuracy-mm 1 --robot-accuracy-deg 0.1)
    for seed in $(seq 1 "$seeds"); do
      data="$work/$scenario-$budget-$seed"
      "$cli" --quiet simulate --scenario "$scenario" --sets "$sets" --frames 2 --seed "$seed" \
        --out "$data" "${flags[@]}"
      "$cli" --quiet evaluate "$data" --filters on --methods "tcp,$rig,bundle" --reference truth \
        --out "$data-out" > "$data.txt"
      row="$rig $budget $seed"
      for method in tcp "$rig" bundle; do
        row+=" $(actual "$data.txt" "$method") $(expected "$data.txt" "$method")"
      done
      echo "$row"
      rm -rf "$data" "$data-out"
    done
  done
done | tee "$work/rows" | awk '{printf "%-13s %-8s seed %-3s actual / expected at the corners (mm): tcp %.3f / %.3f  %s %.3f / %.3f  bundle %.3f / %.3f\n",
  $1, $2, $3, $4, $5, $1, $6, $7, $8, $9}'

echo
awk '{k = $1 " " $2; n[k]++
  for (j = 0; j < 3; ++j) {a2[k, j] += $(4 + 2 * j) ^ 2; e2[k, j] += $(5 + 2 * j) ^ 2}
  best_a = 0; best_e = 0
  for (j = 1; j < 3; ++j) {
    if ($(4 + 2 * j) < $(4 + 2 * best_a)) best_a = j
    if ($(5 + 2 * j) < $(5 + 2 * best_e)) best_e = j
  }
  right[k] += (best_a == best_e); rig[k] = $1}
  END {for (k in n) printf "%-22s actual / expected, RMS over %d seeds: tcp %.2f  %s %.2f  bundle %.2f; the method expected best was the best in %d of %d\n",
    k, n[k], sqrt(a2[k, 0] / e2[k, 0]), rig[k], sqrt(a2[k, 1] / e2[k, 1]), sqrt(a2[k, 2] / e2[k, 2]), right[k], n[k]}' \
  "$work/rows" | sort
