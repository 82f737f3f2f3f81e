#!/usr/bin/env bash
# Runs every test, Rust and Python, on a fresh machine. Creates .venv (maturin, numpy,
# pytest, mypy 1.x for the stub check, which still checks them for Python 3.9, trimesh
# to read back every mesh output, pye57 to write coloured E57 scans) on first use. The
# scans and the reference meshes the tests measure against are in data/: no test skips
# for want of them.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v cargo >/dev/null 2>&1; then
  echo "error: cargo not found; install Rust from your distribution or with rustup" >&2
  exit 1
fi
PY=${PYTHON:-python3}

# The report's browser test needs Chromium: install Debian's package where we can
# (root with apt-get); otherwise, or if that fails, the test skips with a message.
if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "== installing chromium for the report's browser test (apt-get)"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } >/dev/null 2>&1; then
      echo "NOTE: could not install chromium: the browser test of the HTML report is skipped."
    fi
  else
    echo "NOTE: /usr/bin/chromium is absent: the browser test of the HTML report is skipped."
  fi
fi

echo "== module layering: no import cycle, low layers import no stage"
"$PY" scripts/import_cycles.py

echo "== Rust: cargo test (workspace default members)"
cargo test --workspace --exclude rangefuse-py

echo "== Python: build the extension into .venv and run pytest"
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
.venv/bin/python -m pip install --quiet --disable-pip-version-check "maturin>=1.9,<2" numpy pytest "mypy>=1.15,<2" plyfile tqdm "dask[distributed]" trimesh pye57
# `pip install .` builds the wheel with maturin (PEP 517) and installs it, replacing any
# previous build, so the tests see exactly this checkout.
.venv/bin/python -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps .
.venv/bin/python -m pytest tests/python -q
