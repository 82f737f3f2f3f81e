#!/usr/bin/env bash
# Fuzz run of every target (default 25 s each), on the committed seed corpus, printing
# each target's executions, executions per second and peak memory. Needs a nightly
# toolchain and cargo-fuzz; installs cargo-fuzz when missing.
#
#   bash fuzz/run.sh [seconds per target] [jobs] [targets...]
#
# `jobs` fuzzers run side by side on each target (each for the whole time, sharing the
# corpus). New inputs found go to fuzz/corpus/<target> (commit the interesting ones);
# each fuzzer's log is fuzz/fuzz-<target>-<k>.log. Exits non-zero when any target
# crashes (a panic, an abort, a sanitizer report), times out on one input (-timeout),
# runs out of memory (-rss_limit_mb, or one allocation above it), or libFuzzer stops
# with a non-zero status for any other reason; the inputs are saved under
# fuzz/artifacts/<target>/ (crash-*, timeout-*, oom-*). The other targets still run.
set -uo pipefail
cd "$(dirname "$0")/.."
secs="${1:-25}"
jobs="${2:-1}"
shift $(($# < 2 ? $# : 2))
if ! rustup toolchain list | grep -q nightly; then
  echo "fuzz/run.sh: needs a nightly toolchain (rustup toolchain install nightly)" >&2
  exit 1
fi
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked || exit 1
if [ $# -gt 0 ]; then
  targets="$*"
else
  targets="$(cargo +nightly fuzz list --fuzz-dir fuzz)" || exit 1
fi
# One build of all the targets (release, debug assertions, address sanitizer), then the
# binaries are run directly so that every fuzzer's status and statistics are its own.
if [ $# -gt 0 ]; then
  for target in $targets; do
    cargo +nightly fuzz build --fuzz-dir fuzz "$target" || exit 1
  done
else
  cargo +nightly fuzz build --fuzz-dir fuzz || exit 1
fi
triple="$(rustc +nightly -vV | sed -n 's/^host: //p')"
bin="fuzz/target/$triple/release"
failed=()
total=0
for target in $targets; do
  echo "== fuzz $target for ${secs}s x $jobs"
  mkdir -p "fuzz/corpus/$target" "fuzz/artifacts/$target"
  stamp="$(mktemp)"
  dict=()
  # A target's dictionary is fuzz/dict/<target up to its first _>.dict (e57_xml: e57).
  [ -f "fuzz/dict/${target%%_*}.dict" ] && dict=(-dict="fuzz/dict/${target%%_*}.dict")
  pids=()
  for k in $(seq 1 "$jobs"); do
    "$bin/$target" "fuzz/corpus/$target" -artifact_prefix="fuzz/artifacts/$target/" \
      -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
      -print_final_stats=1 "${dict[@]}" >"fuzz/fuzz-$target-$k.log" 2>&1 &
    pids+=($!)
  done
  status=0
  for k in "${!pids[@]}"; do
    wait "${pids[$k]}" || status=$?
  done
  execs=0
  rss=0
  for k in $(seq 1 "$jobs"); do
    log="fuzz/fuzz-$target-$k.log"
    grep -E "ERROR|panicked|SUMMARY|Test unit written" "$log" | head -5
    e="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
    r="$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)"
    execs=$((execs + ${e:-0}))
    [ "${r:-0}" -gt "$rss" ] && rss="${r:-0}"
  done
  total=$((total + execs))
  found="$(find "fuzz/artifacts/$target" -maxdepth 1 -newer "$stamp" \
    \( -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' -o -name 'leak-*' \) | sort)"
  rm -f "$stamp"
  echo "$target: $execs executions in ${secs}s x $jobs ($((execs / (secs * jobs))) exec/s per fuzzer), peak RSS ${rss} MB, corpus $(ls "fuzz/corpus/$target" | wc -l) files"
  if [ "$status" -ne 0 ] || [ -n "$found" ]; then
    echo "fuzz/run.sh: $target FAILED (libFuzzer status $status); inputs: ${found:-none saved} (logs fuzz/fuzz-$target-*.log)" >&2
    failed+=("$target")
  fi
done
echo "== $total executions in all"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz/run.sh: failed: ${failed[*]}" >&2
  exit 1
fi
