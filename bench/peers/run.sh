#!/usr/bin/env bash
# Side-by-side benchmark of rangefuse against pymeshlab (screened Poisson, APSS, RIMLS,
# VCG, ball pivoting), Open3D Poisson and PCL (MLS + marching cubes, Poisson) on seven
# cases, (a) to (f) and (g) at three resolutions (g50, g100, g200). One command on a
# fresh machine:
#
#   bash bench/peers/run.sh                          # every case and tool, report on stdout
#   bash bench/peers/run.sh --save                   # also bench/results/peers.md/.json
#                                                    # and the error maps in bench/results/peers-images/
#   bash bench/peers/run.sh --cases b,e,g100 --tools rangefuse,poisson8 --timeout 120
#
# Sets up bench/.venv-peers (pymeshlab, open3d, scipy from PyPI, and this repository's
# rangefuse Python package), installs Debian's pcl-tools with apt-get when run as root
# and it is missing (PCL rows are marked skipped otherwise), builds the rangefuse CLI in
# release mode, then runs bench/peers/bench.py. Work files go to out/peers/.
# Set RANGEFUSE_PEERS_REINSTALL=1 to rebuild the rangefuse Python package in the venv.
set -euo pipefail
cd "$(dirname "$0")/../.."

for tool in cargo python3 /usr/bin/time; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "error: $tool not found" >&2
    exit 1
  fi
done

# The virtualenv bench/.venv-peers (shared with bench/speed.sh).
source bench/peers/venv.sh "pymeshlab>=2023.12" "open3d>=0.18" scipy numpy

if ! command -v pcl_mls_smoothing >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing pcl-tools with apt-get ..." >&2
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq pcl-tools) >&2 ||
      echo "note: apt-get could not install pcl-tools; the PCL rows are skipped" >&2
  else
    echo "note: pcl-tools is not installed (needs root and apt-get); the PCL rows are skipped" >&2
  fi
fi

cargo build --release --quiet -p rangefuse-cli
"$venv/bin/python" bench/peers/bench.py "$@"
# With --save, the error maps of the README (bench/results/peers-images/): per case the
# most accurate rangefuse mesh and the most accurate peer's, coloured by distance to the
# ground truth.
for arg in "$@"; do
  if [ "$arg" = --save ]; then
    "$venv/bin/python" bench/peers/pictures.py
  fi
done
