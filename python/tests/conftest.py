"""Shared fixtures of the pmabc Python tests (run by python/ci.sh)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _cli() -> Path:
    """The `pmabc` binary: $PMABC_CLI, else the newest one already built under the cargo
    target directory (`cargo test` builds target/debug/pmabc), else a fresh
    `cargo build -p pmabc-cli`."""
    env = os.environ.get("PMABC_CLI")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    built = [p for p in (target / "release" / "pmabc", target / "debug" / "pmabc") if p.is_file()]
    if built:
        return max(built, key=lambda p: p.stat().st_mtime)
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
