"""Shared fixtures: the repository root and the command-line binary to compare with."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> str:
    """The `hyperstat` binary of this checkout (built with `cargo build --release` if absent)."""
    exe = os.environ.get("HYPERSTAT_BIN") or str(ROOT / "target" / "release" / "hyperstat")
    if not os.path.exists(exe):
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    return exe
