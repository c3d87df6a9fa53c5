#!/bin/sh
# Seed corpus: the built-in scenarios, the bad-input catalogue, past fuzz findings and the
# example scenarios.
set -e
cd "$(dirname "$0")"
mkdir -p corpus/scenario
for f in ../crates/pmabc-sim/scenarios/*.toml ../crates/pmabc-sim/tests/bad_inputs/*.toml ../crates/pmabc-sim/tests/fuzz_regressions/* ../examples/scenarios/*.toml; do
    [ -f "$f" ] && cp "$f" "corpus/scenario/$(basename "$(dirname "$f")")_$(basename "$f")"
done
echo "$(ls corpus/scenario | wc -l) seed files in corpus/scenario"
