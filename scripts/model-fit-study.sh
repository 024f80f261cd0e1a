#!/usr/bin/env bash
# False alarms of the model fit (calib/model_fit.h): on cells simulated with every error drawn from
# the sigmas the simulator writes into rgbdcal.yaml, no bundle's fit should be refuted. Per rig
# (paper-cuboid, paper-double-sided) and seed, a small dataset is simulated and evaluated with the
# filters on; prints per run the bundles' fits, how many were refuted, the least chance, the
# largest chi2 / dof, the largest ratio of the corners' RMS to the views' own, the largest RMS pull
# of a kind of prior (in its sigmas), and the methods left unranked; then the totals.
#
# usage: scripts/model-fit-study.sh [BUILD_DIR] [SEEDS] [SETS]   (defaults: build, 10, 3)
set -euo pipefail
build=${1:-build}
seeds=${2:-10}
sets=${3:-3}
cli="$build/bin/rgbdcal"
[[ -x "$cli" ]] || { echo "no $cli: run 'make build' first" >&2; exit 2; }
command -v python3 >/dev/null || { echo "needs python3" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for scenario in paper-cuboid paper-double-sided; do
  for seed in $(seq 1 "$seeds"); do
    data="$work/$scenario-$seed"
    "$cli" --quiet simulate --scenario "$scenario" --sets "$sets" --frames 1 --seed "$seed" \
      --out "$data" >/dev/null
    "$cli" --quiet evaluate "$data" --out "$data-eval" --filters on --reference truth >/dev/null
    python3 - "$data-eval/results.json" "$scenario" "$seed" <<'EOF'
import json, math, sys
results = json.load(open(sys.argv[1]))
for dataset in results["datasets"]:
    fits = [f for f in dataset["model_fits"] if f["tested"]]
    refuted = [f for f in fits if f["refuted"]]
    pulls = [math.sqrt(p["chi2"] / p["components"]) for f in fits for p in f["priors"].values()]
    unranked = [a["method"] for a in dataset["accuracy"] if not a["ranked"]]
    print(f"{sys.argv[2]} seed {sys.argv[3]}: fits {len(fits)} refuted {len(refuted)} "
          f"least chance {min(f['p_value'] for f in fits):.2g} "
          f"chi2/dof up to {max(f['chi2'] / f['dof'] for f in fits):.2f} "
          f"corners up to {max(f['reprojection_rms_px'] / f['views_rms_px'] for f in fits):.3f}x "
          f"pull up to {max(pulls):.2f} sigma unranked {','.join(unranked) or '-'}")
EOF
    rm -rf "$data" "$data-eval"
  done
done | tee "$work/log"
awk '{fits += $5; refuted += $7} END {print "total: " fits " fits, " refuted " refuted"}' "$work/log"
