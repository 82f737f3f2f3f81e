#!/usr/bin/env bash
# Seeds the corpora of the E57, PTX, LAS/LAZ, XYZ/PTS and .mlp targets with files the
# tests' writers make (fuzz/examples/seeds.rs), then minimises every one of those
# corpora with `cargo fuzz cmin`: a smallest set of inputs (set cover, at most 8 KB each)
# reaching the same edges is kept.
#
#   bash fuzz/seed.sh [targets...]     (default: e57 e57_xml las mlp ptx xyz)
set -euo pipefail
cd "$(dirname "$0")/.."
targets="${*:-e57 e57_xml las mlp ptx xyz}"
seeds="$(mktemp -d)"
trap 'rm -rf "$seeds"' EXIT
# A plain (debug, unsanitised) build of the example, apart from the fuzz build.
CARGO_TARGET_DIR=target cargo +nightly run --manifest-path fuzz/Cargo.toml --example seeds -- "$seeds"
for target in $targets; do
  mkdir -p "fuzz/corpus/$target"
  [ -d "$seeds/$target" ] && cp "$seeds/$target"/* "fuzz/corpus/$target/"
  cargo +nightly fuzz cmin --fuzz-dir fuzz "$target" "fuzz/corpus/$target" -- -set_cover_merge=1 -use_counters=0 -max_len=8192 -rss_limit_mb=2048 -timeout=10
  echo "$target: $(ls "fuzz/corpus/$target" | wc -l) files, $(du -sh "fuzz/corpus/$target" | cut -f1)"
done
