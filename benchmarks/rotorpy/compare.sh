#!/usr/bin/env bash
# Side-by-side speed of pmabc and RotorPy on 10 s of simulated flight, each at its own
# default settings (issue 5): RotorPy's SE3 controller at 100 Hz (scipy RK45 per 10 ms step)
# against pmabc's PMABC (Corrected) with RK4 at dt = 1e-4 (the paper's study S1, 100x finer).
# Creates its own virtual environment, installs RotorPy from PyPI, runs both several times,
# and prints the medians and the ratio of simulated seconds per wall second.
#   benchmarks/rotorpy/compare.sh [REPEATS]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
repeats="${1:-5}"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet rotorpy
fi
(cd "$root" && cargo build --release -q -p pmabc-cli)
rotorpy_json="$("$venv/bin/python" "$here/rotorpy_run.py" "$repeats" 2>/dev/null | tail -n 1)"
pm_walls=()
pm100_walls=()
pmfc_walls=()
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# The same flight with the law as 1 kHz flight code (docs/scenarios.md, "Flight code"): a
# discrete controller and the plant integrated between its ticks, the architecture of
# RotorPy's own loop. S1's printed file has its [sensors] table commented out.
"${CARGO_TARGET_DIR:-$root/target}/release/pmabc" scenario print S1 > "$tmp/s1fc.toml"
printf '\n[sensors]\nrate_hz = 1000.0\nupdate = "discrete"\n' >> "$tmp/s1fc.toml"
wall() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_time_s"])' "$1"; }
for _ in $(seq "$repeats"); do
    # pmabc's default: a log row every 10 steps (1 kHz).
    "${CARGO_TARGET_DIR:-$root/target}/release/pmabc" run S1 --out "$tmp/s1" > /dev/null
    pm_walls+=("$(wall "$tmp/s1/summary.json")")
    # The same flight logged at RotorPy's 100 Hz (a row every 100 steps), for reference.
    "${CARGO_TARGET_DIR:-$root/target}/release/pmabc" run S1 --log-every 100 --out "$tmp/s1b" > /dev/null
    pm100_walls+=("$(wall "$tmp/s1b/summary.json")")
    "${CARGO_TARGET_DIR:-$root/target}/release/pmabc" run "$tmp/s1fc.toml" --out "$tmp/s1fc" > /dev/null
    pmfc_walls+=("$(wall "$tmp/s1fc/summary.json")")
done
python3 - "$rotorpy_json" "${pm_walls[*]}" "${pm100_walls[*]}" "${pmfc_walls[*]}" <<'PY'
import json, statistics, sys
r = json.loads(sys.argv[1])
pm = [float(w) for w in sys.argv[2].split()]
pm100 = [float(w) for w in sys.argv[3].split()]
pmfc = [float(w) for w in sys.argv[4].split()]
rp_med = statistics.median(r["wall_s"])
pm_med = statistics.median(pm)
pm100_med = statistics.median(pm100)
rp_rate = r["sim_s"] / rp_med
pm_rate = 10.0 / pm_med
pm100_rate = 10.0 / pm100_med
print(f"RotorPy  (SE3, 100 Hz, RK45 per step): median {rp_med:.3f} s wall for {r['sim_s']:.0f} s -> {rp_rate:8.1f} sim-s/wall-s ({r['steps']} steps)")
print(f"pmabc    (PMABC corrected, RK4 1e-4):   median {pm_med:.3f} s wall for 10 s -> {pm_rate:8.1f} sim-s/wall-s (100000 steps, metrics on, log at its default 1 kHz)")
print(f"pmabc    (same, log at RotorPy's 100 Hz): median {pm100_med:.3f} s wall for 10 s -> {pm100_rate:8.1f} sim-s/wall-s")
print(f"ratio: pmabc is {pm_rate / rp_rate:.1f}x faster in simulated time per wall second, with 100x finer steps (both at their defaults)")
print(f"ratio with pmabc logging at 100 Hz: {pm100_rate / rp_rate:.1f}x")
pmfc_rate = 10.0 / statistics.median(pmfc)
print(f"pmabc    (PMABC as 1 kHz flight code, RK4 1e-4 between ticks): median {statistics.median(pmfc):.3f} s wall for 10 s -> {pmfc_rate:8.1f} sim-s/wall-s")
print(f"ratio with pmabc as flight code (RotorPy's architecture, not pmabc's default): {pmfc_rate / rp_rate:.1f}x")
PY
