# Sourced by bench/peers/run.sh and bench/speed.sh: creates bench/.venv-peers when it is
# missing, installs the PyPI packages given as arguments into it, and this repository's
# rangefuse Python package (`pip install .`, built once; RANGEFUSE_PEERS_REINSTALL=1
# rebuilds it). Run from the repository root. Sets `venv` and `peers_python`.
#
#   source bench/peers/venv.sh "pymeshlab>=2023.12" numpy
venv=bench/.venv-peers
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
peers_python="$venv/bin/python"
_pip="$peers_python -m pip --disable-pip-version-check -q"
$_pip install "$@" "maturin>=1.9,<2"
if ! "$peers_python" -c "import rangefuse" 2>/dev/null || [ -n "${RANGEFUSE_PEERS_REINSTALL:-}" ]; then
  echo "building the rangefuse Python package into $venv ..." >&2
  $_pip install --force-reinstall --no-deps .
fi
unset _pip
