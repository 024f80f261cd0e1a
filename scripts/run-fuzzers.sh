#!/usr/bin/env bash
# Runs every libFuzzer binary in BIN_DIR (named *_fuzz) for SECONDS each, seeded from the corpus that
# BIN_DIR/rgbdcal_fuzz_seeds writes (small inputs made with the tests' writers); new inputs go to a
# scratch corpus.
# Fails if any target finds a crash, leak or hang.
set -euo pipefail
bin_dir=$1
seconds=${2:-60}
shopt -s nullglob
targets=("$bin_dir"/*_fuzz)
if [ ${#targets[@]} -eq 0 ]; then
  echo "run-fuzzers: no fuzz targets in $bin_dir" >&2
  exit 1
fi
corpus_root=$(mktemp -d)
trap 'rm -rf "$corpus_root"' EXIT
"$bin_dir/rgbdcal_fuzz_seeds" "$corpus_root" >/dev/null
status=0
for target in "${targets[@]}"; do
  name=$(basename "$target")
  seeds="$corpus_root/$name"
  work=$(mktemp -d)
  mkdir -p "$seeds"
  echo "== $name: ${seconds}s"
  if ! "$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
      -artifact_prefix="$work/" -print_final_stats=1 "$work" "$seeds" 2>"$work/log"; then
    status=1
    tail -40 "$work/log"
    mkdir -p findings && cp "$work"/crash-* "$work"/leak-* "$work"/timeout-* findings/ 2>/dev/null || true
    echo "run-fuzzers: $name FAILED; reproducer(s) copied to findings/" >&2
    continue
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$work/log" || true
  rm -rf "$work"
done
exit $status
