#!/usr/bin/env bash
# Accuracy against scanner noise (issue 21, "support from the data"): the simulated
# bunny at several `rangefuse simulate --noise` levels, reconstructed by rangefuse with
# `--smoothing auto` (h from the measured noise), by rangefuse at the fixed h = 1.5
# spacings, and by pymeshlab's screened Poisson depth 8 and 10 on the same samples and
# normals (bench/peers/bench.py's way: `peer.py export`, then the filter with PEERS.md's
# parameters); every mesh scored by `rangefuse compare` against the simulation's truth.
#
#   bash bench/noise_sweep.sh                 # every level, report on stdout
#   bash bench/noise_sweep.sh --save          # also bench/results/noise-sweep-<UTC date>.md
#   NOISES="0 1e-4" bash bench/noise_sweep.sh # some levels
#
# Campaigns: `rangefuse simulate bun_zipper.ply --views 10 --seed 1 --width 400
# --height 300 --noise N --rotation 0 --translation 0` (as in
# bench/results/noise-sweep-2026-12-18.md), reconstructed from `true_poses.conf` with
# the default options otherwise (`--align auto`, which keeps the true poses).
# bun_zipper.ply: $RANGEFUSE_ZIPPER, else ../shared/data/stanford-bunny-zipper-reconstruction/
# beside the repository (or beside the main checkout of a git worktree).
# Work files in $BENCH_DIR (default out/noise-sweep), campaigns and peers' meshes reused.
# Accuracies do not depend on the machine's load; the times printed do.
#
# Needs bash, python3, cargo. Sets up bench/.venv-peers (pymeshlab, numpy, the rangefuse
# Python package for the export), as bench/peers/run.sh does.
set -euo pipefail
cd "$(dirname "$0")/.."

save=0
for a in "$@"; do
  case "$a" in
    --save) save=1 ;;
    *) echo "usage: bash bench/noise_sweep.sh [--save]" >&2; exit 2 ;;
  esac
done

NOISES=${NOISES:-"0 2.5e-5 5e-5 1e-4 2e-4 4e-4"}
BENCH_DIR=${BENCH_DIR:-out/noise-sweep}
repo=$(pwd)
main_root=$(dirname "$(git rev-parse --path-format=absolute --git-common-dir 2>/dev/null || echo "$repo/.git")")
zipper=${RANGEFUSE_ZIPPER:-}
for cand in "$repo/../shared/data/stanford-bunny-zipper-reconstruction/bun_zipper.ply" \
            "$main_root/../shared/data/stanford-bunny-zipper-reconstruction/bun_zipper.ply"; do
  if [ -z "$zipper" ] && [ -f "$cand" ]; then zipper=$cand; fi
done
if [ -z "$zipper" ] || [ ! -f "$zipper" ]; then
  echo "noise_sweep: SKIPPED: bun_zipper.ply not found (set RANGEFUSE_ZIPPER)" >&2
  exit 0
fi

source bench/peers/venv.sh "pymeshlab>=2023.12" numpy
cargo build --release --quiet -p rangefuse-cli
rf="${CARGO_TARGET_DIR:-$repo/target}/release/rangefuse"
peer=("$peers_python" "$repo/bench/peers/peer.py")
# pymeshlab's OpenMP threads spin while they wait: on a shared machine that made
# Poisson depth 8 take 417 s instead of seconds (bench/peers/bench.py runs it so too).
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$BENCH_DIR"
started=$(date -u '+%Y-%m-%d %H:%M UTC')
load_before=$(cut -d' ' -f1-3 /proc/loadavg)

# `rangefuse compare` of mesh $1 with truth $2: "accuracy-median chamfer" (world units).
score() {
  "$rf" compare "$1" "$2" 2>&1 | awk '/^median/ {m=$2} /^chamfer/ {c=$2} END {print m, c}'
}
um() { awk -v x="$1" 'BEGIN {printf "%.1f", x * 1e6}'; }

rows=()
for n in $NOISES; do
  d="$BENCH_DIR/sw_$n"
  if [ ! -f "$d/simulation.json" ]; then
    "$rf" simulate "$zipper" -o "$d" --views 10 --seed 1 --width 400 --height 300 \
      --noise "$n" --rotation 0 --translation 0 -q >/dev/null
  fi
  if [ ! -f "$d/cloud.ply" ]; then
    "${peer[@]}" export "$d/true_poses.conf" "$d" >/dev/null
  fi
  truth="$d/truth.ply"
  t0=$(date +%s.%N)
  line=$("$rf" reconstruct "$d/true_poses.conf" -o "$d/auto.ply" -q --smoothing auto | grep '^support:' || true)
  t1=$(date +%s.%N)
  "$rf" reconstruct "$d/true_poses.conf" -o "$d/fixed.ply" -q --smoothing 1.5 >/dev/null
  t2=$(date +%s.%N)
  for dd in 8 10; do
    if [ ! -f "$d/poisson$dd.ply" ]; then
      "${peer[@]}" pymeshlab generate_surface_reconstruction_screened_poisson "$d/cloud.ply" \
        "$d/poisson$dd.ply" "depth=$dd" >/dev/null
    fi
  done
  read -r am ac <<<"$(score "$d/auto.ply" "$truth")"
  read -r fm fc <<<"$(score "$d/fixed.ply" "$truth")"
  read -r p8m p8c <<<"$(score "$d/poisson8.ply" "$truth")"
  read -r p10m p10c <<<"$(score "$d/poisson10.ply" "$truth")"
  h=$(sed -n 's/^support: h = \([0-9.]*\) spacings.*/\1/p' <<<"$line")
  noise=$(sed -n 's/.*measured noise \([0-9.e+-]*\) (\([0-9.]*\) spacings.*/\1 (\2 s)/p' <<<"$line")
  best=$(awk -v a="$p8m" -v b="$p10m" 'BEGIN {print (a < b ? a : b)}')
  ratio=$(awk -v a="$am" -v b="$best" 'BEGIN {printf "%.2f", a / b}')
  secs=$(awk -v a="$t0" -v b="$t1" -v c="$t2" 'BEGIN {printf "%.1f / %.1f", b - a, c - b}')
  row="| $n | ${noise:-none} | ${h:-?} | $(um "$am") / $(um "$ac") | $(um "$fm") / $(um "$fc") | $(um "$p8m") / $(um "$p8c") | $(um "$p10m") / $(um "$p10c") | $ratio | $secs |"
  echo "$row" >&2
  rows+=("$row")
done

commit=$(git rev-parse --short HEAD)
dirty=$(git status --porcelain -- crates | grep -q . && echo " (crates/ has uncommitted changes)" || true)
report=$(cat <<EOF
# Accuracy against scanner noise: \`bash bench/noise_sweep.sh\`, $(date -u +%Y-%m-%d)

- date: $started; machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; load average $load_before at the start, $(cut -d' ' -f1-3 /proc/loadavg) at the end (times depend on it, accuracies do not)
- commit: $commit$dirty (release build)
- command: \`NOISES="$NOISES" bash bench/noise_sweep.sh\`
- campaigns: \`rangefuse simulate bun_zipper.ply --views 10 --seed 1 --width 400 --height 300 --noise N --rotation 0 --translation 0\`; reconstructed from \`true_poses.conf\` (\`--align auto\` keeps them)
- rangefuse auto: \`rangefuse reconstruct true_poses.conf -o m.ply --smoothing auto\` (h from the measured noise, docs/design.md section 6); fixed: \`--smoothing 1.5\`
- screened Poisson: pymeshlab \`generate_surface_reconstruction_screened_poisson(depth=8|10)\` on the same samples and normals (\`bench/peers/peer.py export\`)
- scores: \`rangefuse compare MESH truth.ply\`, accuracy median / Chamfer, micrometres; "auto / best" is rangefuse auto's accuracy median over the better Poisson's (goal: at most 1.2)

| noise sigma | estimated (spacings) | auto h (spacings) | rangefuse auto | rangefuse h = 1.5 | Poisson 8 | Poisson 10 | auto / best | seconds auto / fixed |
|---:|---|---:|---|---|---|---|---:|---|
$(printf '%s\n' "${rows[@]}")
EOF
)
echo "$report"
if [ "$save" = 1 ]; then
  out="bench/results/noise-sweep-$(date -u +%Y-%m-%d).md"
  echo "$report" >"$out"
  echo "written to $out" >&2
fi
