"""Shared fixtures of the pmabc Python tests (run by python/ci.sh)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _cli() -> Path:
    """The `pmabc` binary: $PMABC_CLI, else one already built under the cargo target
    directory (release preferred), else a fresh `cargo build -p pmabc-cli`."""
    env = os.environ.get("PMABC_CLI")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "pmabc"
        if p.is_file():
            return p
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("no pmabc binary and no cargo to build one")
    subprocess.run([cargo, "build", "-q", "-p", "pmabc-cli"], cwd=REPO, check=True)
    return target / "debug" / "pmabc"


@pytest.fixture(scope="session")
def pmabc_cli() -> Path:
    """Path of the `pmabc` command-line binary."""
    return _cli()


@pytest.fixture(scope="session")
def repo() -> Path:
    """The repository root."""
    return REPO
