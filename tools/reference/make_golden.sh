#!/usr/bin/env bash
# Regenerate the golden data crates/pmabc-sim/tests/golden/*.csv with the independent Python
# reference (tools/reference/pmabc_ref.py; numpy in a venv under tools/reference/.venv).
#
#   tools/reference/make_golden.sh              # write the golden CSVs
#   tools/reference/make_golden.sh --compare    # also run pmabc on every case (release build
#                                               # in $CARGO_TARGET_DIR or target/) and print the
#                                               # agreement per column (tools/reference/compare.py)
#   ONLY_ENV=1 tools/reference/make_golden.sh   # only the environment cases (pmabc_ref_env.py)
#   ONLY_BASELINES=1 tools/reference/make_golden.sh  # only the PID / SE(3) cases
#                                               # (pmabc_ref_baselines.py)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet numpy
fi
py="$venv/bin/python"
gold="$root/crates/pmabc-sim/tests/golden"
cases="s1_corrected s1_abc s1_faithful s2_corrected s1_corrected_10s s1_practical s3_corrected s3_freeze s3_thrust_priority"
# third pass (README "Third pass"): the spec §8 switches on S1, S0, S4 and `literal`
cases="$cases s1_emod s1_lumped s1_pred_error s1_weighted s1_box s1_unified s1_split_outside"
cases="$cases s1_paper_plus s1_paper_minus s1_paper_mixed s1_fixed_point s1_bouabdallah s1_q_text"
cases="$cases s1_single_gun s0_abc s4_dt25"
cases="$cases s1_paper26 s1_ppy_plus_one s1_dist_off s1_sign_estimate s1_alt_paper_sign s1_no_reproject s1_box_smooth s2_paper"
# disagreement 13 fixed in pmabc (a mass interval with the projection off)
cases="$cases s1_abc_mass_bounds_10s"
# golden6 pass (README "golden6 pass"): the fire-control hold and the force/torque injections
cases="$cases s1_fire_hold s1_injection"
# cases logged at every step (compared at every step, not on the 1 ms grid)
step_cases="s4_start literal_start"
[ -n "${ONLY_ENV:-}" ] && cases="" && step_cases=""
[ -n "${ONLY_BASELINES:-}" ] && cases="" && step_cases=""
# generate SCRIPT CASE…: write each case's golden CSV with the reference script SCRIPT
generate() {
    local script="$1" c
    shift
    for c in "$@"; do
        echo "reference: $c"
        "$py" "$here/$script" --case "$c" --golden --out "$gold/$c.csv"
    done
}
# compare SCRIPT LOG_EVERY LABEL CASE…: pmabc (the release binary $bin) and the reference
# logged every LOG_EVERY steps into $tmp, compared per column (--compare only)
compare() {
    local script="$1" every="$2" label="$3" c
    shift 3
    for c in "$@"; do
        "$bin" run "$gold/$c.toml" --log-every "$every" --out "$tmp/$c" > /dev/null
        "$py" "$here/$script" --case "$c" --log-every "$every" --out "$tmp/$c/ref.csv"
        echo "== $c ($label)"
        "$py" "$here/compare.py" "$tmp/$c/timeseries.csv" "$tmp/$c/ref.csv"
    done
}
generate pmabc_ref.py $cases $step_cases
# The environment cases (actuators, wind, trajectories, sensors): tools/reference/pmabc_ref_env.py
env_cases="s2_rotor_dynamics s2_rotor_dynamics_measured s2_rotor_dynamics_practical s2_efficiency s2_wind traj_quintic traj_circle traj_figure_eight traj_min_jerk s1_latency s1_rate s1_rate_latency s1_rate_practical s2_wind_quadratic s2_rotor_dynamics_bouabdallah traj_steps s1_bias_practical s1_bias_latency_practical s2_rotor_dynamics_rate traj_figure_eight_2s s2_rotor_dynamics_latency"
[ -n "${ONLY_BASELINES:-}" ] && env_cases=""
generate pmabc_ref_env.py $env_cases
# The PID and SE(3) baselines: tools/reference/pmabc_ref_baselines.py (README "Baselines pass")
baseline_cases="pid_quintic se3_quintic pid_circle se3_circle pid_s6_start se3_s6_start"
baseline_cases="$baseline_cases pid_steps pid_s1_recoil se3_s1_recoil pid_steps_up"
# golden6 pass: the baselines with rotor limits and with noise-free sensors (latency, biases)
baseline_cases="$baseline_cases pid_s1_rotor se3_s1_rotor pid_quintic_sensors se3_quintic_sensors"
baseline_cases="$baseline_cases pid_s1_thrust_priority se3_quintic_rate"
[ -n "${ONLY_ENV:-}" ] && baseline_cases=""
generate pmabc_ref_baselines.py $baseline_cases
# Differential pass (README "Differential pass (sampled sweep runs)"): paper-sweep runs frozen
# as golden cases, tools/reference/differential.py (DIFF_CASES; their .toml files are written
# by `differential.py --golden NAME OUT.csv OUT.toml` too, and committed)
diff_cases="diff_abc_payload diff_practical_payload diff_practical diff_corrected diff_corrected_payload"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && diff_cases=""
for c in $diff_cases; do
    echo "reference: $c"
    "$py" "$here/differential.py" --golden "$c" "$gold/$c.csv"
done
# Dormand–Prince pass (README "Dormand–Prince (golden8)"): `integrator = "dopri5"` cases,
# tools/reference/pmabc_ref_dopri5.py (written from the integrate.rs module docs); the dt = 1 ms
# case is compared at every step
dopri5_cases="dopri5_s1_abc dopri5_s1_abc_offgrid"
dopri5_step_cases="dopri5_s1_abc_dt1ms"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && dopri5_cases="" && dopri5_step_cases=""
generate pmabc_ref_dopri5.py $dopri5_cases $dopri5_step_cases
# golden9 pass (README "Remaining gaps (golden9)"): several shots with fire_hold (overlapping
# and nested hold windows, a severity-0 shot), PID's rate-integrator limit, and the baselines
# with rotor dynamics and with deterministic wind: tools/reference/pmabc_ref_gap9.py
gap9_cases="gap9_hold_overlap gap9_hold_nested gap9_hold_severity0 gap9_pid_rate_int_lim"
gap9_cases="$gap9_cases gap9_pid_rotor_dynamics gap9_se3_rotor_dynamics gap9_se3_wind"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && gap9_cases=""
generate pmabc_ref_gap9.py $gap9_cases
# golden10 pass (README "PID velocity-integrator limits (golden10)"): PID's velocity
# integrators at their state limits (g/K_i,z under a sustained force on z; acc_xy_max/K_i,xy
# under a force on x during a move that accelerates with it):
# tools/reference/pmabc_ref_baselines.py (GAP10_CASES, READINGS["vel_int"])
gap10_cases="gap10_pid_vel_int_lim_z gap10_pid_vel_int_lim_x"
[ -n "${ONLY_ENV:-}" ] && gap10_cases=""
generate pmabc_ref_baselines.py $gap10_cases
# golden11 pass (README "golden11"): the last deterministic combinations: shots on the step of
# a payload event and a fire_hold of 0 (the hold then covers the pulse), PID's y velocity
# integrator and both horizontal ones at their limits at once (one limit per axis), the
# vertical one at its limit while the thrust saturates, and the
# baselines with rotor lag and thrust priority, with wind and rotor lag together, and with
# quadratic drag: tools/reference/pmabc_ref_gap11.py
gap11_shot_cases="gap11_shot_pickup gap11_shot_drop gap11_fire_hold0"
gap11_baseline_cases="gap11_pid_vel_int_lim_y gap11_pid_vel_int_lim_xy"
gap11_baseline_cases="$gap11_baseline_cases gap11_pid_vel_int_lim_z_thrust"
gap11_baseline_cases="$gap11_baseline_cases gap11_pid_rotor_thrust_priority"
gap11_baseline_cases="$gap11_baseline_cases gap11_se3_rotor_thrust_priority"
gap11_baseline_cases="$gap11_baseline_cases gap11_pid_wind_rotor gap11_se3_wind_rotor"
gap11_baseline_cases="$gap11_baseline_cases gap11_pid_quadratic_drag gap11_se3_quadratic_drag"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && gap11_shot_cases=""
[ -n "${ONLY_ENV:-}" ] && gap11_baseline_cases=""
generate pmabc_ref_gap11.py $gap11_shot_cases $gap11_baseline_cases
# golden12 pass (README "golden12"): the last deterministic gaps: shots whose pulses overlap
# (pairwise and nested) with and without fire_hold, fire_hold = 0 with several shots, the
# baselines with rotor efficiencies (rotor_limited and rotor_dynamics), and the thrust-priority
# allocation with omega_min > 0 under PMABC and PID (with and without rotor lag):
# tools/reference/pmabc_ref_gap12.py
gap12_shot_cases="gap12_pulses_overlap gap12_pulses_overlap_hold gap12_fire_hold0_shots"
gap12_shot_cases="$gap12_shot_cases gap12_tp_omega_min"
gap12_baseline_cases="gap12_pid_efficiency gap12_se3_efficiency"
gap12_baseline_cases="$gap12_baseline_cases gap12_pid_rotor_efficiency gap12_se3_rotor_efficiency"
gap12_baseline_cases="$gap12_baseline_cases gap12_pid_tp_omega_min gap12_pid_rotor_tp_omega_min"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && gap12_shot_cases=""
[ -n "${ONLY_ENV:-}" ] && gap12_baseline_cases=""
generate pmabc_ref_gap12.py $gap12_shot_cases $gap12_baseline_cases
# golden13 pass (README "golden13"): a sensor group on its own clock (`sample_hz` and `latency`
# inside a group's table): a 200 Hz position fix on S2 (with and without a constant bias), a
# group beside the section's clock with latency, a group under a sample-and-hold controller, a
# group on the step's own clock: tools/reference/pmabc_ref_gap13.py
gap13_cases="gap13_s2_position_fix gap13_s2_position_fix_bias gap13_s1_group_beside_clock"
gap13_cases="$gap13_cases gap13_s1_group_rate_hz gap13_s1_group_step_clock"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && gap13_cases=""
generate pmabc_ref_gap13.py $gap13_cases
# golden14 pass (README "golden14"): the DI accelerations from Levant's differentiator
# (`accel = { kind = "levant", lipschitz = L }`, errata N19) on S1 under `corrected` and
# `practical` (L = 1000, recoil severity 0.3) and with L = 1e4: tools/reference/pmabc_ref_gap14.py
gap14_cases="gap14_s1_levant_sev03 gap14_s1_levant_practical_sev03 gap14_s1_levant_1e4"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && gap14_cases=""
generate pmabc_ref_gap14.py $gap14_cases
# golden15 pass (README "golden15"): group clocks under a sample-and-hold controller (a clock
# faster than `rate_hz`, a group latency under it), several groups on different clocks with
# constant biases on S2 (under `practical` and with Levant), and Levant on S2, under rotor
# limits, on a clocked rate group and under rate_hz: tools/reference/pmabc_ref_gap15.py
gap15_cases="gap15_s1_group_faster_than_rate_hz gap15_s1_group_latency_rate_hz"
gap15_cases="$gap15_cases gap15_s2_groups_practical gap15_s2_groups_levant gap15_s2_levant"
gap15_cases="$gap15_cases gap15_s3_levant gap15_s1_levant_rate_group gap15_s1_levant_rate_hz"
[ -n "${ONLY_ENV:-}${ONLY_BASELINES:-}" ] && gap15_cases=""
generate pmabc_ref_gap15.py $gap15_cases
# --compare: pmabc on every case above against the reference, column by column
if [ "${1:-}" = "--compare" ]; then
    bin="${CARGO_TARGET_DIR:-$root/target}/release/pmabc"
    [ -x "$bin" ] || { echo "build it first: cargo build --release -p pmabc-cli" >&2; exit 1; }
    tmp="$(mktemp -d)"
    compare pmabc_ref.py 10 "1 ms grid" $cases
    compare pmabc_ref.py 1 "every step" $step_cases
    compare pmabc_ref_env.py 10 "1 ms grid" $env_cases
    compare pmabc_ref_baselines.py 10 "1 ms grid" $baseline_cases
    # differential.py takes its case and log interval positionally
    for c in $diff_cases; do
        "$bin" run "$gold/$c.toml" --log-every 50 --out "$tmp/$c" > /dev/null
        "$py" "$here/differential.py" --case "$c" "$tmp/$c/ref.csv" 50
        echo "== $c (1 ms grid)"
        "$py" "$here/compare.py" "$tmp/$c/timeseries.csv" "$tmp/$c/ref.csv"
    done
    compare pmabc_ref_dopri5.py 10 "every 10 steps" $dopri5_cases
    compare pmabc_ref_dopri5.py 1 "every step" $dopri5_step_cases
    compare pmabc_ref_gap9.py 10 "1 ms grid" $gap9_cases
    compare pmabc_ref_baselines.py 10 "1 ms grid" $gap10_cases
    compare pmabc_ref_gap11.py 10 "1 ms grid" $gap11_shot_cases $gap11_baseline_cases
    compare pmabc_ref_gap12.py 10 "1 ms grid" $gap12_shot_cases $gap12_baseline_cases
    compare pmabc_ref_gap13.py 10 "1 ms grid" $gap13_cases
    compare pmabc_ref_gap14.py 10 "1 ms grid" $gap14_cases
    compare pmabc_ref_gap15.py 10 "1 ms grid" $gap15_cases
    rm -rf "$tmp"
fi
