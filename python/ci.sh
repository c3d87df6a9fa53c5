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

venv="${PMABC_VENV:-.venv-ci}"
start=$(date +%s)

echo "== python: fresh venv in $venv"
rm -rf "$venv"
python3 -m venv "$venv"
py="$venv/bin/python"
"$py" -m pip install -q --disable-pip-version-check maturin

echo "== python: maturin build --release (crates/pmabc-py)"
rm -rf "$venv/wheels"
"$venv/bin/maturin" build --release -q -m crates/pmabc-py/Cargo.toml -o "$venv/wheels"

echo "== python: install the wheel with numpy, pytest, rotorpy, ray, pandas"
"$py" -m pip install -q --disable-pip-version-check "$venv"/wheels/pmabc-*.whl numpy pytest rotorpy ray pandas

echo "== python: pytest python/tests"
set +e
"$py" -m pytest python/tests -q -s -p no:cacheprovider
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "pytest collected no tests: python/tests must not be empty" >&2
    exit 1
fi
echo "== python: done in $(( $(date +%s) - start )) s (pytest exit code $rc)"
exit "$rc"
