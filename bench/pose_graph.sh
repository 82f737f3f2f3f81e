#!/usr/bin/env bash
# Benchmark of the global registration's solve (issue 22's goal: a pose graph of 1,000
# range maps in at most 10 s): the sparse solver (`solve_poses`) against the dense
# reference (`solve_poses_dense`) on synthetic grids of 100, 1,000 and 3,000 range maps,
# as a Markdown report: the machine and toolchain, then the example `bench_pose_graph`'s
# table. Arguments go to the example, for example:
#
#   bash bench/pose_graph.sh                          # report on stdout
#   bash bench/pose_graph.sh --dense-max 1000         # dense reference at 1,000 too (minutes)
#   bash bench/pose_graph.sh --save                   # also write bench/results/pose-graph-<date>.md
#
# Builds with the committed profile only (no target-cpu flags). Needs no data set.
set -euo pipefail
cd "$(dirname "$0")/.."

save=""
args=()
for a in "$@"; do
  if [ "$a" = "--save" ]; then save=1; else args+=("$a"); fi
done
cargo build --release --quiet -p rangefuse --example bench_pose_graph
bin="${CARGO_TARGET_DIR:-target}/release/examples/bench_pose_graph"

report() {
  echo "# Pose graph solve, $(date -u '+%Y-%m-%d')"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- CPU: $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1), nproc $(nproc)"
  echo "- memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo 2>/dev/null)"
  echo "- kernel: $(uname -sr)"
  echo "- $(rustc --version)"
  echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- crates/rangefuse/src 2>/dev/null || echo ' (crates/rangefuse/src modified)')"
  echo "- load average before the run: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)"
  echo "- command: \`bash bench/pose_graph.sh ${args[*]:-}\`"
  echo
  "$bin" "${args[@]}"
  echo
  echo "- load average after the run: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)"
}

if [ -n "$save" ]; then
  out="bench/results/pose-graph-$(date -u +%Y-%m-%d).md"
  report | tee "$out"
  echo "written: $out" >&2
else
  report
fi
