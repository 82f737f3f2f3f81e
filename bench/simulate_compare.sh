#!/usr/bin/env bash
# Benchmark of the virtual range scanner and the surface comparison, as a Markdown
# report: the machine and toolchain; the bunny case (simulate 10 views of Stanford's
# bun_zipper.ply, reconstruct them with `rangefuse reconstruct`, score the result with
# `rangefuse compare`, once from the misaligned registered poses and once from the true
# poses); the two performance goals timed on whole commands (simulate 10 views of
# 640 x 480 of a 1M-triangle mesh; compare with 1M samples each way); and the stage
# table of the `bench_simulate` example.
#
#   bash bench/simulate_compare.sh            # report on stdout
#   bash bench/simulate_compare.sh --save     # also write bench/results/simulate-compare-<date>.md
#
# Builds with the committed profile only (no target-cpu flags). The bunny case is
# skipped with a message when data/bunny/reconstruction/bun_zipper.ply is absent.
set -euo pipefail
cd "$(dirname "$0")/.."

save=""
for a in "$@"; do
  if [ "$a" = "--save" ]; then save=1; fi
done
if ! command -v cargo >/dev/null 2>&1; then
  echo "error: cargo not found; install Rust from your distribution or with rustup" >&2
  exit 1
fi
cargo build --release --quiet -p rangefuse-cli -p rangefuse --example bench_simulate
bin="${CARGO_TARGET_DIR:-target}/release"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
zipper=data/bunny/reconstruction/bun_zipper.ply

# Runs a command, prints it, its output in a code block, and its wall time and peak
# memory from /usr/bin/time.
timed() {
  echo
  echo "\`\`\`"
  echo "\$ ${*/#$bin\//}"
  /usr/bin/time -f "wall %e s, user %U s, system %S s, peak memory %M KiB" "$@" 2>&1
  echo "\`\`\`"
}

report() {
  echo "## Machine and build"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- CPU: $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1), nproc $(nproc)"
  echo "- memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo 2>/dev/null)"
  echo "- kernel: $(uname -sr)"
  echo "- $(rustc --version)"
  echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- crates 2>/dev/null || echo ' (crates modified)')"
  echo "- load average before the run: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)"
  echo "- command: \`bash bench/simulate_compare.sh ${*}\`"
  echo
  echo "## Bunny: simulate, reconstruct, compare"
  if [ -f "$zipper" ]; then
    timed "$bin/rangefuse" simulate "$zipper" -o "$tmp/sim" --views 10 --seed 1
    timed "$bin/rangefuse" reconstruct "$tmp/sim/scans.conf" -o "$tmp/rec.ply"
    timed "$bin/rangefuse" compare "$tmp/rec.ply" "$tmp/sim/truth.ply"
    echo
    echo "F-score at 0.1 mm (4 noise standard deviations):"
    timed "$bin/rangefuse" compare "$tmp/rec.ply" "$tmp/sim/truth.ply" --threshold 0.0001 -q
    echo
    echo "From the true poses (no misalignment), same samples:"
    timed "$bin/rangefuse" reconstruct "$tmp/sim/true_poses.conf" -o "$tmp/rec_true.ply" -q
    timed "$bin/rangefuse" compare "$tmp/rec_true.ply" "$tmp/sim/truth.ply" --threshold 0.0001 -q
  else
    echo
    echo "SKIPPED: $zipper not found (the shared data is not beside this checkout)."
  fi
  echo
  echo "## Goals, whole commands on a 1M-triangle mesh"
  "$bin/examples/bench_simulate" --save-meshes "$tmp" > /dev/null
  timed "$bin/rangefuse" simulate "$tmp/bumpy.ply" -o "$tmp/bumpy_sim" --views 10
  timed "$bin/rangefuse" compare "$tmp/bumpy2.ply" "$tmp/bumpy.ply" --samples 1000000
  echo
  echo "## Stages (bench_simulate example, median of 5 runs)"
  echo
  "$bin/examples/bench_simulate" --runs 5
}

if [ -n "$save" ]; then
  out="bench/results/simulate-compare-$(date -u +%Y-%m-%d).md"
  report "$@" | tee "$out.raw"
  echo "written: $out.raw (add the analysis above it and rename to $out)" >&2
else
  report "$@"
fi
