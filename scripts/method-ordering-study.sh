#!/usr/bin/env bash
# Monte Carlo: do the errors against the truth reference order the pose methods as their pose errors
# do? One hand-eye calibration (the demo's quick one: 15 poses, refined), then per seed and per rig
# (paper-cuboid, paper-double-sided) a small dataset with the default error budget and again with a
# unit without depth-scale bias (--depth-bias 0), each evaluated with the filters on. Prints per run
# the pooled RMSE against the truth of tcp, the rig chain and the truth poses, and each method's pose
# error at its board's corners (RMS); then per rig and budget how often TCP beats the rig chain in
# RMSE and at the corners, how often the truth poses are the floor, and the mean excess over that
# floor.
#
# CELL is simulate's --cell: per-rig (the robot taught to face each rig) or shared (the cuboid's six
# positions for both rigs, the double-sided pair tilted 45 deg where the cuboid stood).
#
# usage: scripts/method-ordering-study.sh [BUILD_DIR] [SEEDS] [SETS] [CELL]
#        (defaults: build, 8, 3, per-rig)
set -euo pipefail
build=${1:-build}
seeds=${2:-8}
sets=${3:-3}
cell=${4:-per-rig}
cli="$build/bin/rgbdcal"
[[ -x "$cli" ]] || { echo "no $cli: run 'make build' first" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$cli" --quiet simulate --scenario handeye --poses 15 --frames 2 --seed 1 --out "$work/handeye"
"$cli" --quiet handeye "$work/handeye" --refine --out "$work/handeye.yaml" > /dev/null

# From the tables evaluate prints (filters on): pooled RMSE against the truth of METHOD, and the
# pose error at the corners of METHOD.
rmse() { awk -v m="$2" '$1 == m && $2 == "truth" && $3 == "pooled" {print $6}' "$1"; }
corners() { awk -v m="$2" '$0 ~ "pose error vs truth, " m " " {
  for (i = 1; i <= NF; ++i) if ($i == "corners") print $(i + 1)}' "$1"; }

for scenario in paper-cuboid paper-double-sided; do
  rig=${scenario#paper-}
  for budget in default no-depth-bias; do
    flags=()
    [[ $budget == no-depth-bias ]] && flags=(--depth-bias 0)
    for seed in $(seq 1 "$seeds"); do
      data="$work/$scenario-$budget-$seed"
      # (--tcp-from-cam names a file in the dataset folder, so it must be there first.)
      mkdir -p "$data"
      cp "$work/handeye.yaml" "$data/"
      "$cli" --quiet simulate --scenario "$scenario" --sets "$sets" --frames 2 --seed "$seed" \
        --tcp-from-cam handeye.yaml --cell "$cell" --out "$data" "${flags[@]}"
      "$cli" --quiet evaluate "$data" --filters on --methods "tcp,$rig,truth" --reference truth \
        --out "$data-out" > "$data.txt"
      echo "$rig $budget $seed $(rmse "$data.txt" tcp) $(rmse "$data.txt" "$rig")" \
        "$(rmse "$data.txt" truth) $(corners "$data.txt" tcp) $(corners "$data.txt" "$rig")"
      rm -rf "$data" "$data-out"
    done
  done
done | tee "$work/rows" | awk '{printf "%-13s %-14s seed %-3s RMSE vs truth: tcp %6.3f  %s %6.3f  truth %6.3f mm; at the corners: tcp %.3f  %s %.3f mm\n", $1, $2, $3, $4, $1, $5, $6, $7, $1, $8}'

echo
awk '{k = $1 " " $2; n[k]++; rmse_win[k] += ($4 < $5); corner_win[k] += ($7 < $8)
  floor[k] += ($6 <= $4 && $6 <= $5); et[k] += $4 - $6; er[k] += $5 - $6}
  END {for (k in n) printf "%-28s TCP better: RMSE %d of %d, corners %d of %d; truth the floor %d of %d; mean excess over it: tcp %+.3f, rig %+.3f mm\n",
    k, rmse_win[k], n[k], corner_win[k], n[k], floor[k], n[k], et[k] / n[k], er[k] / n[k]}' \
  "$work/rows" | sort
