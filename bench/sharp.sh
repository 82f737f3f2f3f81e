#!/usr/bin/env bash
# Sharp features: Extended Marching Cubes (--extractor emc) and the robust implicit MLS
# (--operator rimls) against Marching Cubes and the surfel projection.
#
# 1. The extraction stage on the real bunny scans, mc against emc for each operator,
#    from the per-stage table the CLI prints (time of the "extraction" row).
# 2. The cube and the chamfered block of crates/rangefuse/tests/sharp.rs (simulated
#    campaigns scored against their truth), whose figures the tests print.
# 3. The cube's Hausdorff ratio (emc + rimls / mc + surfel) on seeds 7, 1, 2, 3 of its
#    campaign (an ignored test, about a minute per seed).
#
# Usage: bash bench/sharp.sh [bunny.conf]   (default: data/bunny/bun.conf)
set -euo pipefail
cd "$(dirname "$0")/.."
conf="${1:-data/bunny/bun.conf}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo build --release -q -p rangefuse-cli
bin=target/release/rangefuse
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "date: $(date -u +%FT%TZ)"
if [ -f "$conf" ]; then
  for op in surfel rimls; do
    for ex in mc emc; do
      echo "== bunny: --operator $op --extractor $ex (load $(cut -d' ' -f1-3 /proc/loadavg))"
      "$bin" reconstruct "$conf" -o "$out/bunny-$op-$ex.ply" --operator "$op" --extractor "$ex" 2>&1 \
        | grep -E "vertices|extended|field|extraction|total" || true
    done
  done
else
  echo "bunny scans not found at $conf: skipping the extraction timing"
fi
echo "== simulated cube and chamfered block (load $(cut -d' ' -f1-3 /proc/loadavg))"
cargo test -q -p rangefuse --test sharp -- --nocapture --test-threads 1 2>&1 \
  | grep -vE "^(running|test result|$)"
echo "== cube over seeds 7, 1, 2, 3 (load $(cut -d' ' -f1-3 /proc/loadavg))"
cargo test -q -p rangefuse --test sharp cube_hausdorff_ratio_over_seeds -- --ignored --nocapture 2>&1 \
  | grep -E "^seed"
