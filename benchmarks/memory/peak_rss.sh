#!/usr/bin/env bash
# Peak resident memory (VmHWM, from /usr/bin/time -v) of `pmabc sweep` for several run
# counts (issue 5: a sweep's peak RSS must stay under 100 MB whatever the number of runs,
# because results stream to runs.csv and no per-step history is kept).
#   benchmarks/memory/peak_rss.sh [RUN COUNTS...]     (default: 100 1000)
# Prints one line per run count: runs, peak RSS in MB, wall seconds.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(100 1000)
target="${CARGO_TARGET_DIR:-$root/target}"
(cd "$root" && cargo build --release -q -p pmabc-cli)
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
printf '%8s %12s %8s\n' runs peak_rss_MB wall_s
for n in "${counts[@]}"; do
    rm -rf "$tmp/out"
    /usr/bin/time -v "$target/release/pmabc" sweep "$here/short.toml" --runs "$n" \
        --out "$tmp/out" > /dev/null 2> "$tmp/time.txt"
    kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$tmp/time.txt")
    wall=$(awk '/Elapsed \(wall clock\)/ {print $NF}' "$tmp/time.txt")
    rows=$(($(wc -l < "$tmp/out/runs.csv") - 1))
    [ "$rows" -eq "$n" ] || { echo "runs.csv has $rows rows, expected $n" >&2; exit 1; }
    printf '%8s %12.1f %8s\n' "$n" "$(echo "$kb / 1024" | bc -l)" "$wall"
done
