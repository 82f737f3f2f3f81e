#!/usr/bin/env bash
# Benchmark of the registration refinement (`rangefuse align`, `reconstruct --align`),
# as a Markdown report on stdout:
#  - the real Stanford bunny scans perturbed per scan by 0.3 degrees and 0.5 mm (seed
#    2026, the first scan kept as the reference), refined: median residual between
#    overlapping scans, and reconstructions compared with Stanford's bun_zipper.ply;
#    also Stanford's own registration refined;
#  - a virtual bunny campaign (`rangefuse simulate` of bun_zipper.ply, 8 views, each
#    but the first misaligned by 0.3 degrees and 0.5 mm) whose true poses are known.
#
#   bash bench/register.sh > bench/results/register-<date>.md
#
# Measures against the bundled data/bunny/reconstruction/bun_zipper.ply.
set -euo pipefail
cd "$(dirname "$0")/.."
zipper=data/bunny/reconstruction/bun_zipper.ply
if [ ! -f "$zipper" ]; then
  echo "SKIPPED: $zipper not found (the shared scan data is not beside this checkout)"
  exit 0
fi
cargo build --release --quiet -p rangefuse-cli
bin="$(pwd)/${CARGO_TARGET_DIR:-target}/release/rangefuse"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp data/bunny/*.ply data/bunny/bun.conf "$tmp/"

block() { echo; echo '```'; echo "\$ ${*/#$bin/rangefuse}"; "$@" 2>&1 | sed "s#$tmp/##g"; echo '```'; }
score() { # mesh reference label
  echo "| $3 | $("$bin" compare "$1" "$2" --vertices --threshold 0.0005 --json -q | python3 -c '
import json, sys
j = json.load(sys.stdin)
a, c = j["accuracy"], j["completeness"]
print(" | ".join("%.4f" % (v * 1e3) for v in (a["median"], a["p95"], c["median"], c["p95"], j["chamfer"])) + " | %.2f %%" % (100 * (1 - a["within_threshold"])))
') |"
}

echo "# Registration refinement, $(date -u '+%Y-%m-%d')"
echo
echo "- machine: $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1), nproc $(nproc), $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo)"
echo "- $(rustc --version); commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "- command: \`bash bench/register.sh\`"
echo
echo "## Real bunny: perturbed, refined"
cd "$tmp"
block "$bin" perturb bun.conf -o perturbed.conf --rotation 0.3 --translation 0.0005 --seed 2026 --keep-first -q
block "$bin" align bun.conf -o registered_refined.aln
block "$bin" align perturbed.conf -o perturbed_refined.aln
block "$bin" reconstruct perturbed.conf --align -o perturbed_align.ply
"$bin" reconstruct bun.conf --align off -o registered.ply -q >/dev/null
"$bin" reconstruct perturbed.conf --align off -o perturbed.ply -q >/dev/null
"$bin" reconstruct registered_refined.aln --align off -o registered_refined.ply -q >/dev/null
echo
echo "Distances to bun_zipper.ply, mm (\`rangefuse compare --vertices\`, as in the reconstruction benchmark; far = share of our surface farther than 0.5 mm):"
echo
echo "| scans | acc median | acc p95 | comp median | comp p95 | chamfer | far |"
echo "|---|---:|---:|---:|---:|---:|---:|"
score registered.ply "$OLDPWD/$zipper" "registered (bun.conf)"
score perturbed.ply "$OLDPWD/$zipper" "perturbed"
score perturbed_align.ply "$OLDPWD/$zipper" "perturbed, reconstruct --align"
score registered_refined.ply "$OLDPWD/$zipper" "registered, refined"
echo
echo "## Virtual bunny: known true poses"
block "$bin" simulate "$OLDPWD/$zipper" -o sim --views 8 --rotation 0.3 --translation 0.0005 --seed 1 -q
block "$bin" align sim/scans.conf -o sim/refined.aln
for c in scans.conf true_poses.conf refined.aln; do "$bin" reconstruct "sim/$c" --align off -o "sim/r_$c.ply" -q >/dev/null; done
echo
echo "Distances to the truth, mm:"
echo
echo "| poses | acc median | acc p95 | comp median | comp p95 | chamfer | far |"
echo "|---|---:|---:|---:|---:|---:|---:|"
score sim/r_scans.conf.ply sim/truth.ply "registered as simulated (misaligned)"
score sim/r_true_poses.conf.ply sim/truth.ply "true poses"
score sim/r_refined.aln.ply sim/truth.ply "refined"
