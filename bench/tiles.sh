#!/usr/bin/env bash
# Benchmark of the tiled / out-of-core path (issue 7) against the in-core one, on a
# synthetic campaign made by `rangefuse simulate` at high resolution: VIEWS views of
# WIDTH x HEIGHT of Stanford's bun_zipper.ply (seeded noise and misalignment, the
# simulator's defaults). Subsets of the campaign (its first N range maps, through a
# .conf) give the cases; each case is reconstructed with `--memory-limit LIMIT` (one
# process: plan, tiles, merge), the streamed merge is run again alone (`rangefuse
# merge`, its own peak memory) and compared byte for byte, and the first case is also
# reconstructed in core. Every run is its own process; wall time and peak resident
# memory (VmHWM) come from /usr/bin/time.
#
#   bash bench/tiles.sh                       # report on stdout
#   bash bench/tiles.sh --save                # also bench/results/tiles-<date>-raw.md
#   CASES="3 11 33" VIEWS=33 WIDTH=3000 HEIGHT=2250 LIMIT=1GB RESOLUTION=720 bash bench/tiles.sh
#
# Needs data/bunny/reconstruction/bun_zipper.ply (bundled), about 3 GB of disk in
# $BENCH_DIR (default: a temporary folder). Builds with the committed release profile.
set -euo pipefail
cd "$(dirname "$0")/.."

save=""
for a in "$@"; do
  if [ "$a" = "--save" ]; then save=1; fi
done
VIEWS=${VIEWS:-33}
WIDTH=${WIDTH:-3000}
HEIGHT=${HEIGHT:-2250}
CASES=${CASES:-"3 11 33"}
LIMIT=${LIMIT:-1GB}
RESOLUTION=${RESOLUTION:-720}
zipper=data/bunny/reconstruction/bun_zipper.ply
if [ ! -f "$zipper" ]; then
  echo "bench/tiles.sh: SKIPPED: $zipper not found" >&2
  exit 0
fi
cargo build --release --quiet -p rangefuse-cli
bin="${CARGO_TARGET_DIR:-target}/release/rangefuse"
if [ -n "${BENCH_DIR:-}" ]; then
  tmp=$BENCH_DIR
  mkdir -p "$tmp"
else
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
fi

# Runs a command; prints it and its output in a code block, then its wall time and
# peak memory; leaves "wall peak_kib" in $tmp/last.
timed() {
  echo
  echo "\`\`\`"
  echo "\$ ${*/#$bin\//} (load average $(cut -d' ' -f1-3 /proc/loadavg))"
  /usr/bin/time -o "$tmp/time" -f "%e %M" "$@" 2>&1 | grep -v '^peak memory' || true
  read -r wall kib <"$tmp/time"
  echo "wall $wall s, peak memory $((kib / 1024)) MiB"
  echo "\`\`\`"
  echo "$wall $kib" >"$tmp/last"
}

report() {
  echo "## Machine and build"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- CPU: $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1), nproc $(nproc)"
  echo "- memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo 2>/dev/null)"
  echo "- kernel: $(uname -sr)"
  echo "- $(rustc --version), release profile"
  echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD -- crates 2>/dev/null || echo ' (crates modified)')"
  echo "- load average before the run: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)"
  echo "- command: \`VIEWS=$VIEWS WIDTH=$WIDTH HEIGHT=$HEIGHT CASES=\"$CASES\" LIMIT=$LIMIT RESOLUTION=$RESOLUTION bash bench/tiles.sh\`"
  echo
  echo "## The campaign"
  timed "$bin" simulate "$zipper" -o "$tmp/sim" --views "$VIEWS" --width "$WIDTH" --height "$HEIGHT" --seed 1 -q
  local rows=""
  for n in $CASES; do
    conf="$tmp/first-$n.conf"
    # The .conf's camera line (if any) and its first n range maps.
    awk -v n="$n" '/^bmesh /{k++; if (k>n) next} {print}' "$tmp/sim/scans.conf" >"$conf"
    # Scan paths in the .conf are relative to it.
    sed -i "s#^bmesh \([^/]\)#bmesh $tmp/sim/\1#" "$conf"
    echo
    echo "## $n range maps"
    echo
    echo "\`\`\`"
    "$bin" info "$conf" -q | awk '/^union/{u=1} u'
    echo "\`\`\`"
    samples=$("$bin" info "$conf" -q | awk '/^union/{u=1} u && $1=="samples"{gsub(",","",$2); print $2; exit}')
    if [ "$n" = "$(echo "$CASES" | cut -d' ' -f1)" ]; then
      timed "$bin" reconstruct "$conf" -o "$tmp/incore-$n.ply" --resolution "$RESOLUTION"
      read -r iw ik <"$tmp/last"
      rows="$rows| $n | $samples | in core | $iw | $(awk -v w="$iw" -v s="$samples" 'BEGIN{printf "%.1f", w/(s/1e6)}') | $((ik / 1024)) | - | - |\n"
    fi
    rm -rf "$tmp/work-$n"
    timed "$bin" reconstruct "$conf" -o "$tmp/tiled-$n.ply" --resolution "$RESOLUTION" --memory-limit "$LIMIT" --work-dir "$tmp/work-$n"
    read -r tw tk <"$tmp/last"
    timed "$bin" merge "$tmp/work-$n" -o "$tmp/merged-$n.ply"
    read -r mw mk <"$tmp/last"
    same=$(cmp -s "$tmp/tiled-$n.ply" "$tmp/merged-$n.ply" && echo "same bytes" || echo "DIFFERENT")
    echo
    echo "merge alone: $same as the whole run's output"
    if [ -f "$tmp/incore-$n.ply" ]; then
      echo
      echo "in core against tiled (vertices bit for bit, faces as sets):"
      echo
      echo "\`\`\`"
      python3 - "$tmp/incore-$n.ply" "$tmp/tiled-$n.ply" <<'EOF' || echo "(python3 check failed)"
import sys
def read(p):
    b = open(p, "rb").read()
    end = b.index(b"end_header\n") + len(b"end_header\n")
    head = b[:end].decode().split("\n")
    nv = nf = 0
    for l in head:
        if l.startswith("element vertex"): nv = int(l.split()[2])
        if l.startswith("element face"): nf = int(l.split()[2])
    stride = (end and (len(b) - end - nf * 13) // max(nv, 1))
    verts = b[end:end + nv * stride]
    faces = set()
    at = end + nv * stride
    import struct
    for i in range(nf):
        t = struct.unpack_from("<3i", b, at + 13 * i + 1)
        k = t.index(min(t))
        faces.add(t[k:] + t[:k])
    return nv, nf, verts, faces
a, b = read(sys.argv[1]), read(sys.argv[2])
print(f"vertices {a[0]} / {b[0]}, faces {a[1]} / {b[1]}, vertex records identical: {a[2] == b[2]}, face sets equal: {a[3] == b[3]}")
EOF
      echo "\`\`\`"
    fi
    rows="$rows| $n | $samples | tiled, \`--memory-limit $LIMIT\` | $tw | $(awk -v w="$tw" -v s="$samples" 'BEGIN{printf "%.1f", w/(s/1e6)}') | $((tk / 1024)) | $mw | $((mk / 1024)) |\n"
    rm -rf "$tmp/work-$n" "$tmp/merged-$n.ply"
  done
  echo
  echo "## Summary"
  echo
  echo "| range maps | samples | path | wall s | s per M samples | peak MiB (whole run) | merge alone, s | merge alone, peak MiB |"
  echo "|---:|---:|---|---:|---:|---:|---:|---:|"
  printf "%b" "$rows"
}

if [ -n "$save" ]; then
  mkdir -p bench/results
  out="bench/results/tiles-$(date -u +%Y-%m-%d)-raw.md"
  report "$@" | tee "$out"
  echo "saved the run to $out (the summary in tiles-<date>.md is written by hand)" >&2
else
  report "$@"
fi
