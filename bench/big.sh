#!/usr/bin/env bash
# A large campaign end to end (issue 22, deliverable 4): a procedural building facade
# (bench/big/facade.py, 60 m x 15 m, 4.5 million triangles) scanned by `rangefuse
# simulate` from COLUMNS x ROWS stations (default 50 x 20 = 1,000 views of 270 x 203,
# about 50 million samples), with scanner noise and misalignment, then reconstructed in
# a memory budget:
#
#   1. the in-core bunny (data/bunny/bun.conf), in the same run, for the reference cost
#      per million samples;
#   2. the campaign at its simulated (misaligned) poses with the defaults and
#      `--memory-limit LIMIT` (the registration step is the default's, `--align auto`);
#   3. the campaign at its true poses (`true_poses.conf`, `--align off`), the same budget;
#   4. with DASK=1 (default), step 2 again through `rangefuse.distributed.reconstruct` on a
#      Dask LocalCluster of 2 worker processes (the .venv that scripts/test.sh makes), and
#      its bytes compared with the CLI's;
#   5. each mesh scored against the facade (`rangefuse compare`, plain and `--rigid`,
#      the gauge-free score of a registered result, with the motion it took).
#
# Every run is its own process; wall time and peak resident memory come from
# /usr/bin/time, the stages from each command's own table.
#
#   bash bench/big.sh                 # report on stdout, files in out/big (BENCH_DIR)
#   bash bench/big.sh --save          # also bench/results/big-<date>.md
#   COLUMNS=10 ROWS=8 FACADE_W=12 FACADE_H=6 bash bench/big.sh     # a 3.8M-sample check
#   RUNS=true DASK=0 bash bench/big.sh    # only the true-pose run (steps 1, 3 and 5)
#
# Disk: about 25 bytes per sample for the scans, plus the work folders and the meshes
# (about 3 GB at the default size). Time: tens of minutes on two cores.
set -euo pipefail
cd "$(dirname "$0")/.."

save=""
for a in "$@"; do
  case "$a" in
    --save) save=1 ;;
    *) echo "bench/big.sh: unknown argument '$a' (only --save)" >&2; exit 2 ;;
  esac
done
COLUMNS=${COLUMNS:-50}
ROWS=${ROWS:-20}
FACADE_W=${FACADE_W:-60}
FACADE_H=${FACADE_H:-15}
WIDTH=${WIDTH:-270}
HEIGHT=${HEIGHT:-203}
DISTANCE=${DISTANCE:-3}
NOISE=${NOISE:-0.0015}
ROTATION=${ROTATION:-0.02}
TRANSLATION=${TRANSLATION:-0.003}
LIMIT=${LIMIT:-2GB}
RUNS=${RUNS:-"registered true"}
DASK=${DASK:-1}
dir=${BENCH_DIR:-out/big}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)

cargo build --release --quiet -p rangefuse-cli
bin="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/rangefuse"

# Runs a command; prints it and its output (progress bars off) in a code block, then
# its wall time and peak memory; leaves "wall peak_kib" in $dir/last and the output in
# $dir/<name>.log.
timed() {
  local name=$1
  shift
  echo
  echo "\`\`\`"
  echo "\$ ${*//$dir\//} (load average $(cut -d' ' -f1-3 /proc/loadavg))"
  /usr/bin/time -o "$dir/time" -f "%e %M" "$@" >"$dir/$name.log" 2>&1 || {
    cat "$dir/$name.log"
    echo "\`\`\`"
    echo "FAILED: $name" >&2
    return 1
  }
  grep -v '^peak memory' "$dir/$name.log" | tail -60
  read -r wall kib <"$dir/time"
  echo "wall $wall s, peak memory $((kib / 1024)) MiB"
  echo "\`\`\`"
  echo "$wall $kib" >"$dir/last"
}

# The samples of a .conf's range maps (rangefuse info).
samples_of() {
  "$bin" info "$1" -q | awk '/^union/{u=1} u && $1=="samples"{gsub(",","",$2); print $2; exit}'
}

# Plain and gauge-free scores of a mesh against the facade, as JSON.
score() {
  "$bin" compare "$1" "$dir/sim/truth.ply" --json -q >"$1.plain.json"
  "$bin" compare "$1" "$dir/sim/truth.ply" --rigid --json -q >"$1.rigid.json"
}

report() {
  echo "# A large campaign: a facade from $((COLUMNS * ROWS)) views in a $LIMIT budget"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- machine: $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1), nproc $(nproc), $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo)"
  echo "- $(rustc --version), release profile; commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- crates 2>/dev/null || echo ' (crates modified)')"
  echo "- load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "- command: \`COLUMNS=$COLUMNS ROWS=$ROWS FACADE_W=$FACADE_W FACADE_H=$FACADE_H WIDTH=$WIDTH HEIGHT=$HEIGHT DISTANCE=$DISTANCE NOISE=$NOISE ROTATION=$ROTATION TRANSLATION=$TRANSLATION LIMIT=$LIMIT DASK=$DASK bash bench/big.sh\`"
  echo
  echo "## The campaign"
  timed facade python3 bench/big/facade.py --mesh "$dir/facade.ply" --viewpoints "$dir/views.txt" \
    --width "$FACADE_W" --height "$FACADE_H" --columns "$COLUMNS" --rows "$ROWS" --distance "$DISTANCE"
  rm -rf "$dir/sim"
  timed simulate "$bin" simulate "$dir/facade.ply" -o "$dir/sim" --viewpoints "$dir/views.txt" \
    --width "$WIDTH" --height "$HEIGHT" --noise "$NOISE" --rotation "$ROTATION" \
    --translation "$TRANSLATION" --seed 1 -q
  read -r sim_wall _ <"$dir/last"
  local n
  n=$(samples_of "$dir/sim/scans.conf")
  echo
  echo "$n samples in $((COLUMNS * ROWS)) range maps ($(du -sh "$dir/sim" | cut -f1) on disk)."

  echo
  echo "## The in-core bunny, for the cost per million samples"
  timed bunny "$bin" reconstruct data/bunny/bun.conf -o "$dir/bunny.ply"
  read -r bunny_wall bunny_kib <"$dir/last"
  local bunny_n
  bunny_n=$(samples_of data/bunny/bun.conf)

  local reg_wall="" reg_kib=0 true_wall="" true_kib=0
  if [[ " $RUNS " == *" registered "* ]]; then
    echo
    echo "## At the simulated poses, the defaults, \`--memory-limit $LIMIT\`"
    rm -rf "$dir/registered.ply.work"
    timed registered "$bin" reconstruct "$dir/sim/scans.conf" -o "$dir/registered.ply" \
      --memory-limit "$LIMIT" --work-dir "$dir/registered.ply.work"
    read -r reg_wall reg_kib <"$dir/last"
    rm -rf "$dir/registered.ply.work"
  fi

  if [[ " $RUNS " == *" true "* ]]; then
    echo
    echo "## At the true poses, \`--align off --memory-limit $LIMIT\`"
    rm -rf "$dir/true.ply.work"
    timed true "$bin" reconstruct "$dir/sim/true_poses.conf" -o "$dir/true.ply" --align off \
      --memory-limit "$LIMIT" --work-dir "$dir/true.ply.work"
    read -r true_wall true_kib <"$dir/last"
    rm -rf "$dir/true.ply.work"
  fi

  local dask_row=""
  if [ "$DASK" = 1 ] && [[ " $RUNS " == *" registered "* ]]; then
    echo
    echo "## Dask LocalCluster, 2 workers, at the simulated poses"
    if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import rangefuse, distributed" 2>/dev/null; then
      echo
      echo "skipped: .venv with the rangefuse package and dask.distributed not found (run bash scripts/test.sh once)"
    else
      rm -rf "$dir/dask.ply.work"
      timed dask .venv/bin/python bench/big/dask_run.py "$dir/sim/scans.conf" "$dir/dask.ply" "$LIMIT"
      read -r dask_wall dask_kib <"$dir/last"
      local same
      same=$(cmp -s "$dir/dask.ply" "$dir/registered.ply" && echo "same bytes as the CLI" || echo "DIFFERENT from the CLI")
      echo
      echo "Dask output: $same."
      dask_row="| Dask LocalCluster (2 workers), simulated poses | $dask_wall | $(awk -v w="$dask_wall" -v s="$n" 'BEGIN{printf "%.1f", w/(s/1e6)}') | $((dask_kib / 1024)) (client process) | $same |"
    fi
  fi

  echo
  echo "## Accuracy against the facade"
  local run
  for run in $RUNS; do
    score "$dir/$run.ply"
  done
  RUNS="$RUNS" python3 - "$dir" <<'EOF'
import json, os, sys
d = sys.argv[1]
print()
print("Accuracy: mesh to facade; completeness: facade to mesh (the facade's unscanned")
print("margins count against it); metres. `rigid` is after moving the mesh rigidly onto")
print("the facade (the motion in the last column).")
print()
print("| mesh | score | accuracy median | accuracy p95 | completeness median | Chamfer | Hausdorff | motion |")
print("|---|---|---:|---:|---:|---:|---:|---|")
for name in os.environ["RUNS"].split():
    for kind in ("plain", "rigid"):
        j = json.load(open(f"{d}/{name}.ply.{kind}.json"))
        motion = "-"
        if kind == "rigid":
            r = j["rigid_fit"]
            motion = f"{r['rotation_deg']:.4f} deg, {r['translation_length']:.3g} m"
        print(
            f"| {name} | {kind} | {j['accuracy']['median']:.4g} | {j['accuracy']['p95']:.4g} "
            f"| {j['completeness']['median']:.4g} | {j['chamfer']:.4g} | {j['hausdorff']:.4g} | {motion} |"
        )
EOF

  echo
  echo "## Summary"
  echo
  echo "| run | wall s | s per M samples | peak MiB | note |"
  echo "|---|---:|---:|---:|---|"
  echo "| in-core bunny ($bunny_n samples) | $bunny_wall | $(awk -v w="$bunny_wall" -v s="$bunny_n" 'BEGIN{printf "%.1f", w/(s/1e6)}') | $((bunny_kib / 1024)) | the reference |"
  per_m() { awk -v w="$1" -v s="$n" 'BEGIN{printf "%.1f", w/(s/1e6)}'; }
  vs_bunny() { awk -v a="$1" -v sa="$n" -v b="$bunny_wall" -v sb="$bunny_n" 'BEGIN{printf "%.2fx the bunny per sample", (a/sa)/(b/sb)}'; }
  [ -n "$reg_wall" ] && echo "| facade, simulated poses, defaults, \`--memory-limit $LIMIT\` ($n samples) | $reg_wall | $(per_m "$reg_wall") | $((reg_kib / 1024)) | $(vs_bunny "$reg_wall") |"
  [ -n "$true_wall" ] && echo "| facade, true poses, \`--align off --memory-limit $LIMIT\` ($n samples) | $true_wall | $(per_m "$true_wall") | $((true_kib / 1024)) | $(vs_bunny "$true_wall") |"
  [ -n "$dask_row" ] && echo "$dask_row"
  echo
  echo "Simulation: $sim_wall s. Load average after: $(cut -d' ' -f1-3 /proc/loadavg)."
}

if [ -n "$save" ]; then
  mkdir -p bench/results
  out="bench/results/big-$(date -u +%Y-%m-%d).md"
  report | tee "$out"
  echo "saved to $out" >&2
else
  report
fi
