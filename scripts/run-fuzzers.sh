#!/usr/bin/env bash
# Runs every libFuzzer binary in BIN_DIR (named *_fuzz) for SECONDS each, seeded from
# fuzz/corpus/<name> (written by the tests) and keeping new inputs in a scratch corpus.
# Fails if any target finds a crash, leak or hang.
set -euo pipefail
bin_dir=$1
seconds=${2:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
shopt -s nullglob
targets=("$bin_dir"/*_fuzz)
if [ ${#targets[@]} -eq 0 ]; then
  echo "run-fuzzers: no fuzz targets in $bin_dir" >&2
  exit 1
fi
status=0
for target in "${targets[@]}"; do
  name=$(basename "$target")
  seeds="$root/fuzz/corpus/$name"
  work=$(mktemp -d)
  mkdir -p "$seeds"
  echo "== $name: ${seconds}s"
  if ! "$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
      -artifact_prefix="$work/" -print_final_stats=1 "$work" "$seeds" 2>"$work/log"; then
    status=1
    tail -40 "$work/log"
    echo "run-fuzzers: $name FAILED; reproducer(s) in $work" >&2
    continue
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$work/log" || true
  rm -rf "$work"
done
exit $status
