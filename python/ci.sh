#!/usr/bin/env bash
# CI for the Python package: a fresh virtual environment under the repository, the wheel built
# by maturin, installed with numpy, pytest, RotorPy, Ray and pandas, then the pytest suite.
# Needs python3 (with venv) and the Rust toolchain; reaches PyPI for the Python packages.
#
#   python/ci.sh              # from anywhere; the venv is .venv-ci/ (PMABC_VENV overrides)
#
# The CLI-equality test runs the `pmabc` binary: $PMABC_CLI, else the newest of
# target/{release,debug}/pmabc (`cargo test` builds the debug one), else it builds it.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="$(realpath -m "${PMABC_VENV:-.venv-ci}")"
start=$(date +%s)

# crates/pmabc-py is its own Cargo workspace, so the main workspace's fmt and clippy skip it.
echo "== python: cargo fmt and clippy of crates/pmabc-py"
cargo fmt --manifest-path crates/pmabc-py/Cargo.toml -- --check
cargo clippy -q --manifest-path crates/pmabc-py/Cargo.toml --all-targets -- -D warnings

echo "== python: fresh venv in $venv"
rm -rf "$venv"
python3 -m venv "$venv"
py="$venv/bin/python"
"$py" -m pip install -q --disable-pip-version-check maturin

echo "== python: maturin build --release (python/pyproject.toml -> crates/pmabc-py)"
# Built from python/, where pyproject.toml names the crate (manifest-path) and the Python
# package; `maturin build -m crates/pmabc-py/Cargo.toml` would ignore that pyproject.toml.
wheels="$venv/wheels"
rm -rf "$wheels"
(cd python && "$venv/bin/maturin" build --release -q -o "$wheels")

echo "== python: install the wheel with numpy, pytest, rotorpy, ray, pandas"
"$py" -m pip install -q --disable-pip-version-check "$wheels"/pmabc-*.whl numpy pytest rotorpy ray pandas

echo "== python: pytest python/tests and the docstring examples of the installed package"
set +e
"$py" -m pytest python/tests -q -s -p no:cacheprovider --doctest-modules --pyargs pmabc
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "pytest collected no tests: python/tests must not be empty" >&2
    exit 1
fi
echo "== python: done in $(( $(date +%s) - start )) s (pytest exit code $rc)"
exit "$rc"
