#!/usr/bin/env bash
# Every test: the Rust suite, then the Python package built from this checkout and its pytest
# suite (which runs the examples) in a fresh virtual environment under target/pyvenv.
# Needs the Rust toolchain and python3 (3.9 or newer) with venv; PyPI must be reachable.
# The lesson's browser tests drive Debian's Chromium (/usr/bin/chromium, or $HYPERSTAT_CHROMIUM):
# installed here when missing and apt-get is usable (as root, or with sudo); else they fail.
set -euo pipefail
cd "$(dirname "$0")"
# The release profile (Cargo.toml), the build `cargo build --release` makes: one build for both.
cargo test --release
CHROMIUM=${HYPERSTAT_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$CHROMIUM" ] && command -v apt-get >/dev/null; then
  SUDO=$([ "$(id -u)" = 0 ] || echo sudo)
  if [ -z "$SUDO" ] || command -v sudo >/dev/null; then
    { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium >/dev/null; } ||
      echo "test.sh: could not install chromium; the browser tests will fail" >&2
  fi
fi
PY=${PYTHON:-python3}
VENV=target/pyvenv
rm -rf "$VENV"
"$PY" -m venv "$VENV"
"$VENV/bin/pip" install --quiet --upgrade pip
"$VENV/bin/pip" install --quiet "maturin>=1.16,<2" pytest "numpy>=1.24" matplotlib playwright
# hyperstat.dask's tests: a LocalCluster of worker processes; dask-jobqueue on the Slurm test cluster.
"$VENV/bin/pip" install --quiet "dask[distributed]" pandas dask-jobqueue
MATURIN_PEP517_ARGS="--profile release" "$VENV/bin/pip" install --quiet ./python
# Imported from site-packages, not from the source folder.
(cd python/tests && HYPERSTAT_BIN="$PWD/../../target/release/hyperstat" "../../$VENV/bin/python" -m pytest -q -p no:cacheprovider .)
