#!/usr/bin/env bash
# Short fuzz run of every target (default 25 s each: about a minute in all), on the
# committed seed corpus. Needs a nightly toolchain and cargo-fuzz; installs cargo-fuzz
# when missing. Usage: bash fuzz/run.sh [seconds per target] [jobs]
# New inputs found go to fuzz/corpus/<target> (commit the interesting ones); a crash
# stops the run with the input saved under fuzz/artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-25}"
jobs="${2:-1}"
if ! rustup toolchain list | grep -q nightly; then
  echo "fuzz/run.sh: needs a nightly toolchain (rustup toolchain install nightly)" >&2
  exit 1
fi
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
for target in $(cargo +nightly fuzz list --fuzz-dir fuzz); do
  echo "== fuzz $target for ${secs}s"
  mkdir -p "fuzz/corpus/$target"
  cargo +nightly fuzz run --fuzz-dir fuzz "$target" "fuzz/corpus/$target" -- \
    -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 -timeout=10 -jobs="$jobs" -workers="$jobs" \
    -print_final_stats=1 2>&1 | grep -E "stat::number_of_executed_units|stat::peak_rss|Done|ERROR|panicked|SUMMARY" || true
  if ls fuzz/artifacts/"$target"/crash-* >/dev/null 2>&1; then
    echo "fuzz/run.sh: $target crashed; inputs in fuzz/artifacts/$target/" >&2
    exit 1
  fi
done
