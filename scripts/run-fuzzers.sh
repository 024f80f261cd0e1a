#!/usr/bin/env bash
# Usage: scripts/run-fuzzers.sh BIN_DIR [SECONDS] [TARGET...]
# Runs every libFuzzer binary in BIN_DIR (named *_fuzz; or only the TARGETs named) for SECONDS each
# (default 60), seeded from the corpus that BIN_DIR/rgbdcal_fuzz_seeds writes (small inputs made
# with the library's writers); new inputs go to a scratch corpus. Prints each target's executions.
# FUZZ_JOBS=N (default 1) runs N targets at a time, each still for SECONDS (one core each).
# Fails if any target finds a crash, leak, sanitizer report, failed property or hang; the
# reproducers are copied to ./findings/.
set -euo pipefail
bin_dir=$1
seconds=${2:-60}
jobs=${FUZZ_JOBS:-1}
shift $(( $# < 2 ? $# : 2 ))
shopt -s nullglob
if [ $# -gt 0 ]; then
  targets=()
  for name in "$@"; do targets+=("$bin_dir/$name"); done
else
  targets=("$bin_dir"/*_fuzz)
fi
if [ ${#targets[@]} -eq 0 ]; then
  echo "run-fuzzers: no fuzz targets in $bin_dir" >&2
  exit 1
fi
corpus_root=$(mktemp -d)
trap 'rm -rf "$corpus_root"' EXIT
"$bin_dir/rgbdcal_fuzz_seeds" "$corpus_root" >/dev/null

# One target; writes its summary line to $corpus_root/<name>.result, and "FAILED" there on failure.
run_one() {
  local target=$1 name seeds work start execs rss corpus
  name=$(basename "$target")
  seeds="$corpus_root/$name"
  work=$(mktemp -d)
  mkdir -p "$seeds"
  echo "== $name: ${seconds}s"
  start=$(date +%s)
  if ! ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} "$target" -max_total_time="$seconds" \
      -timeout=10 -rss_limit_mb=4096 -artifact_prefix="$work/" -print_final_stats=1 \
      "$work" "$seeds" 2>"$work/log"; then
    echo "== $name: FAILED"
    tail -40 "$work/log"
    mkdir -p findings && cp "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* \
      findings/ 2>/dev/null || true
    echo "run-fuzzers: $name FAILED; reproducer(s) copied to findings/" >&2
    echo "$name: FAILED" >"$corpus_root/$name.result"
    return 0
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log")
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$work/log")
  corpus=$(ls "$work" | grep -vc '^log$' || true)
  echo "$name: ${execs:-?} executions in $(( $(date +%s) - start )) s, ${corpus} new inputs," \
    "peak RSS ${rss:-?} MB" >"$corpus_root/$name.result"
  rm -rf "$work"
}

running=0
for target in "${targets[@]}"; do
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$(( running - 1 ))
  fi
  run_one "$target" &
  running=$(( running + 1 ))
done
wait

status=0
echo
echo "run-fuzzers summary:"
for target in "${targets[@]}"; do
  result="$corpus_root/$(basename "$target").result"
  if [ ! -f "$result" ]; then
    echo "$(basename "$target"): FAILED (no result)" >"$result"
  fi
  grep -q ': FAILED' "$result" && status=1
  printf '  %s\n' "$(cat "$result")"
done
exit $status
