#!/usr/bin/env bash
# Every test: the Rust suite, then the Python package built from this checkout and its pytest
# suite (which runs the examples) in a fresh virtual environment under target/pyvenv.
# Needs the Rust toolchain and python3 (3.9 or newer) with venv; PyPI must be reachable.
set -euo pipefail
cd "$(dirname "$0")"
# The profile test-release (Cargo.toml): release optimisations, no LTO, 16 codegen units.
cargo test --profile test-release
PY=${PYTHON:-python3}
VENV=target/pyvenv
rm -rf "$VENV"
"$PY" -m venv "$VENV"
"$VENV/bin/pip" install --quiet --upgrade pip
"$VENV/bin/pip" install --quiet "maturin>=1.16,<2" pytest "numpy>=1.24" matplotlib
# hyperstat.dask's tests: a LocalCluster of worker processes; dask-jobqueue on the Slurm test cluster.
"$VENV/bin/pip" install --quiet "dask[distributed]" pandas dask-jobqueue
MATURIN_PEP517_ARGS="--profile test-release" "$VENV/bin/pip" install --quiet ./python
# Imported from site-packages, not from the source folder.
(cd python/tests && HYPERSTAT_BIN="$PWD/../../target/test-release/hyperstat" "../../$VENV/bin/python" -m pytest -q -p no:cacheprovider .)
