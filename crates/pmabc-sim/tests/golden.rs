//! Golden data from an independent implementation.
//!
//! `tests/golden/<case>.csv` was written by `tools/reference/pmabc_ref.py`, a Python
//! implementation of the closed loop written from the implementation spec, the paper and
//! docs/errata.md only, without reading this crate's or pmabc-core's sources (see
//! `tools/reference/README.md`; regenerate with `tools/reference/make_golden.sh`). Each case
//! `tests/golden/<case>.toml` is run here through the public API, logged by the same
//! [`CsvLog`] as `pmabc run` writes `timeseries.csv`, and every golden column (plant states,
//! references, U₁…U₄, Ω_Φ, all 14 adaptive estimates, the payload) is compared row by row.
//!
//! Cases: S1 under `corrected`, `abc` and `faithful` for 0.6 s with the payload picked up at
//! 0.2 s and dropped at 0.5 s (so the pickup, the recoil at 0.4 s and the drop are all inside);
//! S2 (the position loop) for 2.5 s; S1 under `corrected` for the full 10 s; the same 0.6 s S1
//! under `practical` (nominal-prior DI sign, dirty-derivative accelerations, composite mass
//! law, smooth projection; spec §6.1-§6.4); and S3 (rotor-limited actuators, recoil severity
//! 0.1, spec §1.7) under `corrected` for 0.6 s, where the rotors saturate in the first 7 ms and
//! in the recoil, with the applied U after the allocation compared as well, once as is and once
//! with the adaptation frozen while saturated and once with the thrust-priority allocation
//! (spec §6.6, docs/errata.md N15).
//!
//! Tolerance, from measured round-off growth (not from this crate's output):
//!
//! * Both sides integrate the same ODE with the same fixed-step RK4 at dt = 1e-4 s, so they
//!   differ by round-off only, amplified by the closed loop. Measured on the 1 ms grid
//!   (`tools/reference/make_golden.sh --compare`), as max |Δ| / max|column|: ≤ 3.3e-13 over
//!   the 0.6 s and 2.5 s cases and 1.3e-11 over the 10 s case (worst column β̂_ψ1).
//! * The reference alone, re-associating its RK4 sum (a ~1 ulp change of every step,
//!   `tools/reference/roundoff.py`), drifts by up to 4.6e-12 (0.6 s), 3.0e-12 (S2, 2.5 s) and
//!   6.1e-11 (10 s): that is the closed loop's own round-off amplification, which a different
//!   compiler, libm or FMA contraction could also produce.
//! * TOL = 1e-8 of each column's largest magnitude (the `#max` line: over the whole run on the
//!   1 ms grid) is 160× that worst intrinsic drift, while a 0.1 % change of one gain or
//!   parameter (γ_φ1, c_φ2, kd_z1, I_m, γ_χθ) moves some column by 1e-3 to 0.58 of its scale in
//!   the 0.6 s case (the recoil transient amplifies it): a changed sign or gain fails by orders
//!   of magnitude. (Checked: flipping the sign of the a₄Ω_Φx₈ term of θ̈ in the plant fails
//!   every case by 8e-3 to 1.5; c_φ2 = 4.78 instead of 4.776 fails every case by 8e-4 to 1.8.)
//! * The same two measurements for the cases added later (0.6 s each): pmabc vs the reference
//!   2.7e-13 (`s1_practical`, β̂_φ3), 6.7e-14 (`s3_corrected`, β̂_ψ1), 4.6e-13
//!   (`s3_freeze`, β̂_ψ2) and 1.1e-12 (`s3_thrust_priority`, β̂_θ2); the reference against
//!   itself 1.1e-11, 4.2e-12, 2.7e-12 and 1.4e-11. The rotor clamp is continuous in U (a
//!   min/max of each Ωᵢ²), the smooth projection is Lipschitz, the filter states of the dirty
//!   derivative and the composite law are linear, and the freeze and the allocation's switches
//!   happen at instants decided far above round-off, so none of them amplifies round-off more
//!   than the other cases do. These cases use TOL_NEW = 1e-9, 72× their worst intrinsic
//!   drift: the mass interval under the smooth projection read as the hard interval rule
//!   instead of the component-wise smooth operator (spec §6.4; tools/reference/README.md,
//!   disagreement 4) moves β̂_z2 by 4.2e-9 of its scale, which 1e-8 would not detect. A 0.1 %
//!   change of τ_f or of the prior (0.951) moves `s1_practical` by 1.8 of β̂_φ2's scale, of κ
//!   by 3.2e-4, of ε by 9.7e-4, of τ_m by 9.6e-3; of Ω_max or l moves `s3_*` by 0.52 to 4.0;
//!   toggling the freeze by 1.2 (`s3_corrected`), 46 (`s3_freeze`) and 9.2
//!   (`s3_thrust_priority`); the allocation read as "λ₄ only if λ₄ = 0 is feasible" (README,
//!   disagreement 6) by 2.1.

use pmabc_sim::log::CsvLog;
use pmabc_sim::runner::{run, Observer};
use pmabc_sim::scenario::Scenario;
use std::path::PathBuf;

/// Agreement required, as a fraction of the column's largest |value| (the golden `#max` line).
const TOL: f64 = 1e-8;

/// The same for the `practical` and rotor-limited cases (see the module docs: 72× their worst
/// intrinsic drift, and tight enough to see the reading of the smooth mass interval).
const TOL_NEW: f64 = 1e-9;

/// A CSV table: header and rows (as text; parsed per compared column), and for a golden
/// file the scale of each column after `t`.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    scale: Option<Vec<f64>>,
}

impl Table {
    /// Lines starting with '#' are comments (the golden files' provenance header), except
    /// `#max,…`: max|column| over the whole run on the 1 ms grid, as the reference computed
    /// it (the golden rows are coarser and would miss the peaks of short transients).
    fn parse(text: &str) -> Table {
        let scale = text.lines().find_map(|l| l.strip_prefix("#max,")).map(|l| {
            l.split(',')
                .map(|v| {
                    v.parse::<f64>()
                        .unwrap_or_else(|e| panic!("#max {v:?}: {e}"))
                })
                .collect()
        });
        let mut lines = text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
        let header = lines
            .next()
            .expect("a header line")
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        Table {
            header,
            rows,
            scale,
        }
    }

    fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.header.iter().position(|h| h == name)?;
        Some(
            self.rows
                .iter()
                .map(|r| {
                    r[i].parse::<f64>()
                        .unwrap_or_else(|e| panic!("column {name}: {:?}: {e}", r[i]))
                })
                .collect(),
        )
    }
}

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Run `tests/golden/<case>.toml` and return its log (the `timeseries.csv` columns).
fn simulate(case: &str) -> Table {
    let path = golden_dir().join(format!("{case}.toml"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let cfg = Scenario::from_toml(&text)
        .unwrap_or_else(|e| panic!("{case}.toml: {e}"))
        .resolve()
        .unwrap_or_else(|e| panic!("{case}.toml: {e}"));
    let mut log = CsvLog::new(Vec::new(), cfg.log_every, cfg.controller_q());
    let r = {
        let mut obs: [&mut dyn Observer; 1] = [&mut log];
        run(&cfg, &mut obs).expect("valid settings")
    };
    assert!(r.status.is_ok(), "{case}: {:?}", r.status);
    let bytes = log.into_inner().expect("Vec never fails");
    Table::parse(&String::from_utf8(bytes).expect("the log is UTF-8"))
}

/// Compare every golden column of `want` with `got`: the worst |Δ|/scale (and where), and
/// the first failures beyond [`TOL`].
fn compare(case: &str, want: &Table, got: &Table, tol: f64) -> ((f64, String), Vec<String>) {
    assert_eq!(
        got.rows.len(),
        want.rows.len(),
        "{case}: number of rows (same duration and log interval)"
    );
    let (tg, tw) = (got.column("t").unwrap(), want.column("t").unwrap());
    for (a, b) in tg.iter().zip(&tw) {
        assert!((a - b).abs() < 1e-9, "{case}: row times {a} vs {b}");
    }
    let mut worst = (0.0_f64, String::new());
    let mut failures = Vec::new();
    let scales = want
        .scale
        .as_ref()
        .expect("the golden file has a #max line");
    assert_eq!(want.header[0], "t", "{case}: the first column is t");
    assert_eq!(scales.len() + 1, want.header.len(), "{case}: #max line");
    for (name, &scale) in want.header[1..].iter().zip(scales) {
        let w = want.column(name).unwrap();
        let g = got
            .column(name)
            .unwrap_or_else(|| panic!("{case}: column {name} is not in the log"));
        for ((t, a), b) in tw.iter().zip(&g).zip(&w) {
            let d = (a - b).abs();
            // A column that is 0 throughout in the reference must be 0 here too.
            let ratio = if d == 0.0 { 0.0 } else { d / scale };
            if ratio > worst.0 || ratio.is_nan() {
                worst = (ratio, format!("{name} at t = {t}"));
            }
            if (ratio > tol || ratio.is_nan()) && failures.len() < 12 {
                failures.push(format!(
                    "  {name} at t = {t}: pmabc {a:e}, reference {b:e}, |Δ|/max|col| = {ratio:.3e}"
                ));
            }
        }
    }
    (worst, failures)
}

fn golden(case: &str) -> Table {
    let path = golden_dir().join(format!("{case}.csv"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    Table::parse(&text)
}

/// Run the case and require agreement with its golden file to [`TOL`].
fn check(case: &str) {
    check_tol(case, TOL);
}

/// Run the case and require agreement with its golden file to `tol`·max|column|.
fn check_tol(case: &str, tol: f64) {
    let want = golden(case);
    let got = simulate(case);
    let (worst, failures) = compare(case, &want, &got, tol);
    eprintln!(
        "{case}: worst |Δ|/max|column| = {:.3e} ({})",
        worst.0, worst.1
    );
    assert!(
        failures.is_empty(),
        "{case}: disagreement with the independent reference beyond {tol:e}·max|column| \
         (worst {:.3e}, {}):\n{}",
        worst.0,
        worst.1,
        failures.join("\n")
    );
}

#[test]
fn s1_corrected_matches_the_reference() {
    check("s1_corrected");
}

#[test]
fn s1_abc_matches_the_reference() {
    check("s1_abc");
}

#[test]
fn s1_faithful_matches_the_reference() {
    check("s1_faithful");
}

#[test]
fn s2_position_loop_matches_the_reference() {
    check("s2_corrected");
}

#[test]
fn s1_corrected_full_length_matches_the_reference() {
    check("s1_corrected_10s");
}

#[test]
fn s1_practical_matches_the_reference() {
    check_tol("s1_practical", TOL_NEW);
}

#[test]
fn s3_rotor_limited_matches_the_reference() {
    check_tol("s3_corrected", TOL_NEW);
}

#[test]
fn s3_freeze_on_saturation_matches_the_reference() {
    check_tol("s3_freeze", TOL_NEW);
}

#[test]
fn s3_thrust_priority_allocation_matches_the_reference() {
    check_tol("s3_thrust_priority", TOL_NEW);
}

#[test]
fn the_comparison_detects_a_wrong_value() {
    // The check itself, without a simulation: the golden table against itself passes; against
    // a copy with one value of β̂_φ2 moved by 1e-6 of that column's scale (100× TOL) it fails,
    // naming that column and time.
    let want = golden("s1_corrected");
    let (worst, failures) = compare("self", &want, &want, TOL);
    assert_eq!(worst.0, 0.0);
    assert!(failures.is_empty());
    let col = want
        .header
        .iter()
        .position(|h| h == "beta_phi2_hat")
        .unwrap();
    let scale = want.scale.as_ref().unwrap()[col - 1];
    let mut bad = Table {
        header: want.header.clone(),
        rows: want.rows.clone(),
        scale: None,
    };
    let v: f64 = bad.rows[90][col].parse().unwrap();
    bad.rows[90][col] = format!("{:e}", v + 1e-6 * scale);
    let (worst, failures) = compare("perturbed", &want, &bad, TOL);
    assert_eq!(failures.len(), 1, "{failures:?}");
    assert!(
        failures[0].contains("beta_phi2_hat at t = 0.45"),
        "{failures:?}"
    );
    assert!((worst.0 / 1e-6 - 1.0).abs() < 1e-6, "{}", worst.0);
}

// ---------------------------------------------------------------------------------------------
// Environment cases (tools/reference/pmabc_ref_env.py, written from docs/scenarios.md
// "Actuators", "Wind and sensors", "Trajectories", the spec §1.7/§6.6, errata N7/N9/N15 and the
// doc comments of wind.rs, sensors.rs and trajectory.rs; see tools/reference/README.md):
//
// * rotor dynamics (`s2_rotor_dynamics`: Table 1, τ_m = 20 ms, clamp;
//   `s2_rotor_dynamics_measured`: plausible_k with Ω_max = 700 rad/s, τ_m per rotor, thrust
//   priority acting on 111 of 1001 rows, rotor 4 at 80 %, `omega_phi_eval = "measured"`),
//   rotor efficiency under `rotor_limited` (`s2_efficiency`), all on S2 without the recoil, 1 s
//   (with the recoil, or S1's attitude sines, the saturating rotors make the loop amplify
//   round-off ~1e10 within 0.1 s, in the reference alone as much as against pmabc: README);
// * deterministic wind (`s2_wind`: mean, sine, 1 − cos gust, linear drag, r_cp torque);
// * trajectories (`traj_quintic`, `traj_circle` clockwise with phase, ramp and velocity yaw,
//   `traj_figure_eight` with ramp and velocity yaw, `traj_min_jerk` through 4 waypoints), on
//   S2's disturbances under `abc` (under `corrected` the oracle sgn(β₂ − β̂₂) terms with
//   β₂ = 0 amplify round-off ~1e9 by 0.3 s in these cases: README);
// * sensors without noise on the 0.6 s S1 case: `latency = 2` steps (`s1_latency`),
//   `rate_hz = 2000` (`s1_rate`), both (`s1_rate_latency`, latency 1 sample), and
//   `rate_hz = 2000` under `practical` (`s1_rate_practical`).
//
// Tolerance TOL_ENV = 1e-8 of each column's scale, measured as for the cases above: pmabc
// against the reference ≤ 2.7e-11 (`s2_rotor_dynamics`, β̂_ψ2; every other case ≤ 2.4e-12 but
// s2_rotor_dynamics_measured 9.8e-12 and s2_efficiency 2.0e-11), the reference against
// itself with its RK4 sum re-associated (`tools/reference/roundoff_env.py`) ≤ 1.5e-10
// (`s2_rotor_dynamics`; the others 2.4e-11 or less): 69× the worst intrinsic drift. The other
// readings and small changes move some column by far more (`tools/reference/sensitivity_env.py`):
// τ_m +0.1 % 1.9, drag +0.1 % 2.0, r_cp +0.1 % 5.9e-2, circle radius +0.1 % 4.8e-2, one
// waypoint +1 mm 0.11; the wind evaluated per RK stage instead of held 2.0, r_cp × R F for
// r_cp × Rᵀ F 1.4, no gust 2.1, clamp for thrust priority 1.1, nominal hover speed vs the
// efficiency-corrected one 2.0, Ω_Φ from (U₁, U₄) instead of measured 2.0, equal τ_m 1.9, the
// efficiency ignored 2.0–2.2, a min-jerk spline with zero jerk at the inner knots (C² instead
// of C⁴) 4.1, latency 1 or 3 for 2: 1.7, 3.5,
// rate 2.5 kHz for 2 kHz 2.0, the references at the sample time 2.0; a ramp read as
// Θ = ω(t − T_r) makes the run fail.

/// Agreement required of the environment cases (see the comment above: 69× their worst
/// intrinsic drift).
const TOL_ENV: f64 = 1e-8;

#[test]
fn rotor_dynamics_matches_the_reference() {
    check_tol("s2_rotor_dynamics", TOL_ENV);
}

#[test]
fn rotor_dynamics_thrust_priority_efficiency_measured_omega_phi_matches_the_reference() {
    check_tol("s2_rotor_dynamics_measured", TOL_ENV);
}

#[test]
fn rotor_efficiency_matches_the_reference() {
    check_tol("s2_efficiency", TOL_ENV);
}

/// `s2_rotor_dynamics_measured` under `practical`: the thrust-priority allocation meets a
/// command for which U₄ = 0 is infeasible but a λ₄ > 0 is feasible (first at t = 0.91695 s).
/// The reference takes the largest feasible λ₄ (errata N15), pmabc drops U₄ and scales
/// (U₂, U₃) (`crates/pmabc-core/src/model/actuator.rs` `thrust_priority`, step 2 only when
/// U₄ = 0 is feasible; docs/scenarios.md's wording). They agree to 4.8e-14 until 0.917 s and
/// differ by 0.96 of β̂_θ3's scale after (tools/reference/README.md, environment disagreement
/// E1). Ignored until the lead decides which reading is right.
#[test]
fn rotor_dynamics_practical_matches_the_reference() {
    check_tol("s2_rotor_dynamics_practical", TOL_ENV);
}

#[test]
fn deterministic_wind_matches_the_reference() {
    check_tol("s2_wind", TOL_ENV);
}

#[test]
fn quintic_trajectory_matches_the_reference() {
    check_tol("traj_quintic", TOL_ENV);
}

#[test]
fn circle_trajectory_matches_the_reference() {
    check_tol("traj_circle", TOL_ENV);
}

#[test]
fn figure_eight_trajectory_matches_the_reference() {
    check_tol("traj_figure_eight", TOL_ENV);
}

#[test]
fn min_jerk_trajectory_matches_the_reference() {
    check_tol("traj_min_jerk", TOL_ENV);
}

#[test]
fn sensor_latency_matches_the_reference() {
    check_tol("s1_latency", TOL_ENV);
}

#[test]
fn sample_and_hold_controller_matches_the_reference() {
    check_tol("s1_rate", TOL_ENV);
}

#[test]
fn sample_and_hold_with_latency_matches_the_reference() {
    check_tol("s1_rate_latency", TOL_ENV);
}

#[test]
fn sample_and_hold_practical_matches_the_reference() {
    check_tol("s1_rate_practical", TOL_ENV);
}

// Three more environment cases, measured the same way (pmabc vs reference / reference against
// itself, max |Δ|/max|column|): `s2_wind_quadratic` (quadratic drag F = −C ⊙ ‖v_r‖ v_r)
// 1.8e-13 / 3.8e-13, `s2_rotor_dynamics_bouabdallah` (Ω_Φ = Ω₂ + Ω₄ − Ω₁ − Ω₃ in the plant and
// the controller, measured) 2.0e-11 / 5.3e-11, `traj_steps` (set-point steps) 4.2e-13 /
// 4.2e-13; the drag read per component (C ⊙ |v_r,i| v_r) moves `s2_wind_quadratic` by 1.1.

#[test]
fn quadratic_drag_matches_the_reference() {
    check_tol("s2_wind_quadratic", TOL_ENV);
}

#[test]
fn bouabdallah_omega_phi_with_rotor_dynamics_matches_the_reference() {
    check_tol("s2_rotor_dynamics_bouabdallah", TOL_ENV);
}

#[test]
fn set_point_steps_match_the_reference() {
    check_tol("traj_steps", TOL_ENV);
}

// Constant sensor biases without noise (`practical`, 0.6 s S1): `s1_bias_practical` (position
// 0.01 m, attitude 2 mrad) agrees to 3.6e-13 (reference against itself 1.2e-11); ignoring the
// bias moves it by 2.2.

#[test]
fn constant_sensor_bias_matches_the_reference() {
    check_tol("s1_bias_practical", TOL_ENV);
}

/// Biases on the velocities and rates too, with a latency of 2 steps. The reference starts the
/// `practical` filters (dirty derivatives, the composite law's ż filter) at the first
/// measurement, so that the filtered accelerations start at 0, as
/// `crates/pmabc-core/src/control/pmabc.rs` `initial_state_at` documents; pmabc's
/// `ClosedLoop::initial_state` (`crates/pmabc-sim/src/closed_loop.rs:318`) passes it the true
/// initial state instead, so â(0) = b/τ_f = −1 rad/s² and φ_f(0) = g − 0.4 m/s². With pmabc's
/// reading the reference agrees to 7.5e-13; as is they differ by 0.36 of β̂_θ2's scale
/// (tools/reference/README.md, environment disagreement E2). Ignored until the lead decides.
#[test]
fn sensor_bias_on_rates_with_latency_matches_the_reference() {
    check_tol("s1_bias_latency_practical", TOL_ENV);
}

// Rotor dynamics under sample-and-hold (`s2_rotor_dynamics_rate`: S2 calm, 0.5 kg payload from
// t = 0 so that the rotors start at the hover speed of 2 kg, measured Ω_Φ, 2 kHz): pmabc vs
// reference 1.7e-10 (β̂_φ2, whose scale is 1e-8), the reference against itself 4.3e-10, so
// TOL_ENV is 23× the drift here; the rotor telemetry read at each stage (the reference) rather
// than held with the sample moves the case by 1.7 (β̂_θ2) and φ̇ by 1.4e-2 of its scale.

#[test]
fn rotor_dynamics_under_sample_and_hold_matches_the_reference() {
    check_tol("s2_rotor_dynamics_rate", TOL_ENV);
}

// `traj_figure_eight_2s` (a = 0.2 m, b = 0.3 m, period 4 s, velocity yaw, 2 s): ψ_d passes
// −π at 1.75 s, where the unwrapped heading takes its (−2π, −π) branch (ψ_d reaches −4.0 rad);
// pmabc vs reference 3.3e-13, the reference against itself 3.8e-12.

#[test]
fn figure_eight_heading_branch_matches_the_reference() {
    check_tol("traj_figure_eight_2s", TOL_ENV);
}

// `s2_rotor_dynamics_latency` (S2 calm, rotor dynamics, measured Ω_Φ, sensor latency 3
// steps): pmabc vs reference 1.9e-10, the reference against itself 1.2e-9, so this case takes
// 1e-7 (83× its drift); the rotor telemetry delayed with the state (instead of read at each
// stage, pmabc's and the reference's reading) moves it by 1.7 (β̂_θ2) and U₃ by 3.4e-2.

#[test]
fn rotor_dynamics_with_sensor_latency_matches_the_reference() {
    check_tol("s2_rotor_dynamics_latency", 1e-7);
}
