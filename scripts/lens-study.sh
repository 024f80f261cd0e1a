#!/usr/bin/env bash
# A colour lens the recordings do not state (a D415's colour stream states zero coefficients):
# what it costs each pose method, and what `handeye --refine --intrinsics [--distortion]` and
# rgbdcal.yaml's `color_intrinsics:` win back. One unit with the lens LENS (simulate's
# --color-lens K1,K2[,P1,P2[,K3]]): a 30-pose hand-eye sequence, calibrated three ways (plain
# --refine; with --intrinsics; with --intrinsics --distortion), then the same unit's 3-set
# paper-cuboid with each result as its tcp_from_cam (and, for the last two, as its
# color_intrinsics), evaluated with the filters on against the truth. Prints per calibration the
# truth poses' pooled RMSE (the floor the depth and the lifting set) and, for tcp, cuboid and
# bundle, the mean pose error and the RMS pose error at the corners of the board each view sees.
#
# usage: scripts/lens-study.sh [BUILD_DIR] [LENS] [SEED]   (defaults: build, 0.05,-0.1 and 3)
set -euo pipefail
build=${1:-build}
lens=${2:-0.05,-0.1}
seed=${3:-3}
cli="$build/bin/rgbdcal"
[[ -x "$cli" ]] || { echo "no $cli: run 'make build' first" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$cli" --quiet simulate --scenario handeye --frames 2 --seed "$seed" --color-lens "$lens" \
  --out "$work/handeye"
"$cli" --quiet handeye "$work/handeye" --refine --out "$work/plain.yaml" > /dev/null
"$cli" --quiet handeye "$work/handeye" --refine --intrinsics --out "$work/pinhole.yaml" \
  > /dev/null
"$cli" --quiet handeye "$work/handeye" --refine --intrinsics --distortion \
  --out "$work/lens.yaml" > "$work/lens.txt"
grep -E "^  (colour intrinsics|lens)|warning: the recordings" "$work/lens.txt" || true

rmse() { awk -v m="$2" '$1 == m && $2 == "truth" && $3 == "pooled" {print $6}' "$1"; }
pose() { awk -v m="$2" '$0 ~ "pose error vs truth, " m " " {
  for (i = 1; i <= NF; ++i) { if ($i == "deg,") mm = $(i + 1); if ($i == "corners") c = $(i + 1) }
  print mm "; " c}' "$1"; }

echo
printf '%-46s %8s  %-14s %-14s %-14s\n' "calibration (seed $seed, lens $lens)" "truth" \
  "tcp" "cuboid" "bundle"
for calibration in plain pinhole lens; do
  data="$work/cuboid-$calibration"
  mkdir -p "$data"
  cp "$work/$calibration.yaml" "$data/handeye.yaml"
  "$cli" --quiet simulate --scenario paper-cuboid --sets 3 --frames 2 --seed "$seed" \
    --color-lens "$lens" --tcp-from-cam handeye.yaml --out "$data"
  [[ $calibration != plain ]] && echo "color_intrinsics: handeye.yaml" >> "$data/rgbdcal.yaml"
  "$cli" --quiet evaluate "$data" --filters on --methods tcp,cuboid,bundle,truth \
    --reference truth --out "$data-out" > "$data.txt"
  case $calibration in
    plain) name="recorded (--refine)" ;;
    pinhole) name="--intrinsics, color_intrinsics:" ;;
    lens) name="--intrinsics --distortion, color_intrinsics:" ;;
  esac
  printf '%-46s %8s  %-14s %-14s %-14s\n' "$name" "$(rmse "$data.txt" truth)" \
    "$(pose "$data.txt" tcp)" "$(pose "$data.txt" cuboid)" "$(pose "$data.txt" bundle)"
  grep "warning:.*colour intrinsics" "$data.txt" | sed 's/^/    /' || true
done
echo "(truth: the truth poses' pooled RMSE against the truth, mm; per method: mean pose error, mm;"
echo " RMS pose error at its board's corners, mm)"
