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
//! * Third pass (tools/reference/README.md, "Third pass"): one spec §8 switch per case on the
//!   0.6 s S1 case (`s1_emod` … `s1_single_gun`), S0 (`s0_abc`), S4 at dt = 2.5e-5 (`s4_dt25`)
//!   and at its own dt = 1e-4 for 2 ms (`s4_start`), and the `literal` preset's first 5 steps
//!   (`literal_start`). pmabc vs the reference (1 ms grid; every step for the last two):
//!   ≤ 1.2e-12 of each column's scale (worst `s1_lumped`, β̂_ψ1); the reference against itself
//!   ≤ 1.3e-11 (`s1_lumped`), 3.9e-11 (`s1_pred_error`) and 9.9e-11 (`s4_dt25`). These cases
//!   use TOL_NEW = 1e-9 (10× the worst intrinsic drift of `s4_dt25`, ≥ 25× of the others),
//!   while each switch reverted moves its case by 0.14 to 16 of some column's scale, and the
//!   alternative readings of the spec that pmabc did not take (README disagreements 7–9) by
//!   2e-8 (χ̂ kept under the lumped law, and χ̂ ≠ 0 fails outright), 0.85 (box start at 0)
//!   and 1.7 (PaperMinus in the altitude law under PaperMixed). Two exceptions, argued at
//!   their tests: `literal_start` (TOL, the altitude's U₁ − mg cancellation) and `s0_abc`
//!   (β̂_z2 is round-off only, compared against a 1 kg floor).
//! * Fourth group (beyond that list): `s1_paper26`, `s1_ppy_plus_one`, `s1_dist_off`,
//!   `s1_sign_estimate` (0.2 s, no events), `s1_alt_paper_sign`, `s1_no_reproject`: pmabc vs
//!   the reference ≤ 9.3e-12 (`s1_sign_estimate`, β̂_φ1; the others ≤ 3.7e-13), the reference
//!   against itself ≤ 1.1e-10 (`s1_sign_estimate`; the others ≤ 1.2e-11); TOL_NEW again, 9×
//!   and ≥ 80× those; each switch reverted moves its case by 0.2 to 10 of some column's scale,
//!   the whole-rate reading of the printed mass sign (README disagreement 10) by 1.2.
//!   `s1_box_smooth` (the smooth operator on the box set and the mass interval): 1.7e-13,
//!   the reference against itself 5.1e-12, the hard mass interval instead 1.5e-10, the
//!   standard operator on the box 0.15.
//!   `s2_paper` (the printed ÿ with the printed (44) inversion, 1.5 s): 4.8e-13 (β̂_θ3), the
//!   reference against itself 1.6e-12; the standard pair instead moves it by 2.0 (φ), the
//!   corrected inversion with u_y's sign mirrored (another reading of X4) by 0.11.
//!   (Checked on pmabc itself: m̂_p → 1.001·m̂_p in the `Unified` U₁ and −0.5 → −0.4995 in
//!   Paper26's ϱ̂ rate fail exactly `s1_unified` (7.3e-2) and `s1_paper26` (0.16); the other
//!   32 cases pass.)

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
    assert_agrees(case, &want, tol);
}

/// Run the case and require agreement with `want` (its golden data, scales possibly raised)
/// to `tol`·max|column|.
fn assert_agrees(case: &str, want: &Table, tol: f64) {
    let got = simulate(case);
    let (worst, failures) = compare(case, want, &got, tol);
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

/// `abc` with the mass interval [0, 2] kg for the full 10 s: a configured interval acts also
/// with the projection off (the boundary rule of spec §2.4). Before 15 December it had no
/// effect there and β̂_z2 fell to −0.65 kg as if unbounded, 0.38 of its scale from the
/// reference (tools/reference/README.md, disagreement 13). Agreement 1.5e-14 on the 1 ms grid;
/// the reference against itself (`roundoff.py s1_abc_mass_bounds_10s`) drifts 2.1e-12.
#[test]
fn abc_with_a_mass_interval_matches_the_reference() {
    check_tol("s1_abc_mass_bounds_10s", TOL_NEW);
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

/// [`check_tol`] with the scale of some columns raised to a floor: for a column that is 0 in
/// exact arithmetic and round-off only in floating point, its own max|value| is no scale.
fn check_floor(case: &str, tol: f64, floors: &[(&str, f64)]) {
    let mut want = golden(case);
    if let Some(scale) = want.scale.as_mut() {
        for &(name, floor) in floors {
            let i = want
                .header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("{case}: no column {name}"));
            scale[i - 1] = scale[i - 1].max(floor);
        }
    }
    assert_agrees(case, &want, tol);
}

#[test]
fn s1_e_modification_matches_the_reference() {
    // DiForm::EModification{σ = 10}, β_nom = 0.95·β (spec §2.3, §6.1), recoil severity 0.3:
    // at full severity this closed loop amplifies round-off by ~1e7 in the recoil (the
    // reference against itself drifts 5.6e-6), at 0.3 by no more than the other cases.
    check_tol("s1_emod", TOL_NEW);
}

#[test]
fn s1_lumped_disturbance_matches_the_reference() {
    // DistEstLaw::Lumped{γ_d = 50} (spec §6.5): d̂ per channel, ϱ̂ and χ̂ not estimated.
    check_tol("s1_lumped", TOL_NEW);
}

#[test]
fn s1_prediction_error_mass_sign_matches_the_reference() {
    // SignSource::PredictionError for the mass DI (spec §6.2): S_z = sgn(−ε).
    check_tol("s1_pred_error", TOL_NEW);
}

#[test]
fn s1_weighted_projection_matches_the_reference() {
    // ProjectionMode::Standard{weighted = true} (spec §2.4, E21): Γ-weighted.
    check_tol("s1_weighted", TOL_NEW);
}

#[test]
fn s1_box_set_matches_the_reference() {
    // ProjectionSet::Box with the bounds suggested in spec §2.4 (β₁ ∈ [0.5, 2]·I,
    // β₂ ∈ [−1, 1]·I, β₃ ∈ [0, 5]·I_m); the initial estimate 0 is clamped into the box.
    check_tol("s1_box", TOL_NEW);
}

#[test]
fn s1_unified_altitude_matches_the_reference() {
    // AltitudeStructure::Unified (spec §2.8 Z3): the state is m̂_p.
    check_tol("s1_unified", TOL_NEW);
}

#[test]
fn s1_split_outside_altitude_matches_the_reference() {
    // AltitudeStructure::SplitOutside (spec §2.8 Z3): c_z2 outside β̂_z2 in U_p.
    check_tol("s1_split_outside", TOL_NEW);
}

#[test]
fn s1_paper_plus_alpha_dot_matches_the_reference() {
    check_tol("s1_paper_plus", TOL_NEW);
}

#[test]
fn s1_paper_minus_alpha_dot_matches_the_reference() {
    check_tol("s1_paper_minus", TOL_NEW);
}

#[test]
fn s1_paper_mixed_alpha_dot_matches_the_reference() {
    // PaperMixed (spec §2.1): PaperPlus in the update laws and in the altitude law as
    // printed in (37)–(42), PaperMinus in the attitude control laws (21), (28).
    check_tol("s1_paper_mixed", TOL_NEW);
}

#[test]
fn s1_fixed_point_omega_phi_matches_the_reference() {
    // OmegaPhiEval::FixedPoint{iters = 3} (spec §1.5 gap 4), with S1's attitude sines at 1/4
    // amplitude and no recoil so that no rotor command crosses 0 or Ω_max (where the map is
    // discontinuous and the run amplifies round-off by ~1e10 within 10 ms).
    check_tol("s1_fixed_point", TOL_NEW);
}

#[test]
fn s1_bouabdallah_omega_phi_matches_the_reference() {
    // OmegaPhiDef::Bouabdallah (spec §1.5 gap 3) in the plant and the controller.
    check_tol("s1_bouabdallah", TOL_NEW);
}

#[test]
fn s1_q_text_with_ix_matches_the_reference() {
    // QDef::TextWithIx (spec §1.5 gap 5): Q = h_g m_b/(I_x m_g) in the controller.
    check_tol("s1_q_text", TOL_NEW);
}

#[test]
fn s1_single_gun_recoil_with_kick_matches_the_reference() {
    // RecoilAxes::SingleGun{azimuth = 0.5} with the translational kick (spec §4.3, N13).
    check_tol("s1_single_gun", TOL_NEW);
}

#[test]
fn s0_matches_the_reference() {
    // S0 (no (45) sinusoid, recoil or payload; `abc`), 0.6 s. With m_o known and nothing
    // acting on z, z₈ ≡ 0 and β̂_z2 ≡ 0 in exact arithmetic: the column holds round-off only
    // (max 3.5e-15 kg; the reference against itself differs by 1.8 of that), so it is
    // compared against a 1 kg scale (the payload's size): |Δβ̂_z2| ≤ 1e-9 kg (measured 9e-17).
    check_floor("s0_abc", TOL_NEW, &[("beta_z2_hat", 1.0)]);
}

#[test]
fn s4_plausible_k_matches_the_reference() {
    // S4 (plausible_k) at dt = 2.5e-5, 0.6 s: at its own dt = 1e-4 the start amplifies
    // round-off by ~1e10 (an RK4 step-size effect, tools/reference/README.md).
    check_tol("s4_dt25", TOL_NEW);
}

#[test]
fn s4_plausible_k_start_matches_the_reference() {
    // S4 at dt = 1e-4, the first 2 ms (every step), before that amplification sets in (the
    // reference against itself: 1.4e-14; pmabc vs reference 2.2e-14).
    check_tol("s4_start", TOL_NEW);
}

#[test]
fn literal_start_matches_the_reference() {
    // The `literal` preset (spec §8, every switch as printed, and the paper's ÿ) for its first
    // 5 steps; it overflows at the sixth (docs/errata.md). TOL, not TOL_NEW: z is 6e-13 m here,
    // the result of z̈ = U₁Δ_z/m − g with U₁ − mg ≈ 1e-6 N, so one ulp of g (1.8e-15 m/s²) is
    // ~1e-9 of z̈ at the first step; measured 8.8e-11 of z's scale, everything else ≤ 1e-13.
    check_tol("literal_start", TOL);
}

#[test]
fn s1_paper26_estimators_match_the_reference() {
    // DistEstLaw::Paper26{oracle_sign = true} (spec §2.2): ϱ̂̇ = −(γ_ϱ/2)Sz_r, χ̂̇ = −(γ_χ/2)SQz_r.
    check_tol("s1_paper26", TOL_NEW);
}

#[test]
fn s1_paper_pitch_yaw_with_unit_sign_matches_the_reference() {
    // DistEstLaw::PaperPitchYaw{oracle_sign = false}: S = +1 (spec §2.2).
    check_tol("s1_ppy_plus_one", TOL_NEW);
}

#[test]
fn s1_disturbance_estimators_off_match_the_reference() {
    check_tol("s1_dist_off", TOL_NEW);
}

#[test]
fn s1_estimate_sign_matches_the_reference() {
    // SignSource::Estimate, Sⱼ = sgn(β̂ⱼ), for the attitude DI (spec §2.3); 0.2 s without
    // events, because sgn(β̂₂) of the zero β₂ chatters and the longer run amplifies round-off
    // (the reference against itself: 1.1e-10 here, 3.9e-9 by 0.4 s, O(1) in the recoil).
    check_tol("s1_sign_estimate", TOL_NEW);
}

#[test]
fn s1_printed_mass_update_sign_matches_the_reference() {
    // AltUpdateSign::PaperLiteral (spec §2.8 Z1) with the Lyapunov-consistent mass DI: the
    // printed sign of (42)'s gradient term, β̂̇_z2 = γ[+z₈(g + α̇₄) + S_zD_z]
    // (tools/reference/README.md, disagreement 10).
    check_tol("s1_alt_paper_sign", TOL_NEW);
}

#[test]
fn s1_without_reprojection_matches_the_reference() {
    // reproject = false (spec §2.4); the mass interval's discrete clamp goes with it
    // (README, disagreement 11).
    check_tol("s1_no_reproject", TOL_NEW);
}

#[test]
fn s1_box_set_under_the_smooth_projection_matches_the_reference() {
    // The smooth operator (ε = 0.1) on the box set, component-wise (spec §6.4), and on the mass
    // interval (docs/errata.md N16), `corrected` otherwise.
    check_tol("s1_box_smooth", TOL_NEW);
}

#[test]
fn s2_paper_y_accel_and_inversion_match_the_reference() {
    // YAccelSign::Paper with PositionToAngle::Paper (spec §1.2, §2.9 X4: θ_d = asin(u_x),
    // φ_d = asin(u_y), ψ ignored) on S2, 1.5 s (at 1.5322 s β̂_θ3 passes within 2e-15 of I_m at a
    // step boundary and the oracle sgn is then decided by round-off; README observations).
    // Without the pickup β̂_z2 is round-off only (≤ 5e-12 kg), compared against a 1 kg scale.
    check_floor("s2_paper", TOL_NEW, &[("beta_z2_hat", 1.0)]);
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
/// command for which U₄ = 0 is infeasible but a λ₄ > 0 is feasible (first at t = 0.91695 s,
/// 33 RK stages). Both sides take the largest feasible λ₄ (errata N15); before 15 December
/// pmabc dropped U₄ and scaled (U₂, U₃) there, and the case differed by 0.96 of β̂_θ3's scale
/// after 0.917 s (tools/reference/README.md, environment disagreement E1).
///
/// Tolerance 1e-7: the two sides agree to 4.8e-14 until the first such stage; after it the
/// saturated allocation amplifies round-off (the reference against itself with its RK4 sum
/// re-associated, `roundoff_env.py s2_rotor_dynamics_practical`, drifts by 1.2e-9 over
/// [0.8, 1) s against ≤ 6.5e-13 before), and pmabc's λ₄ (the interval of the four ratio
/// bounds) and the reference's differ in their last bits: measured 1.3e-8 (β̂_φ3 at 0.985 s),
/// 8× under the tolerance, and the other rule is 1e7 times over it.
#[test]
fn rotor_dynamics_practical_matches_the_reference() {
    check_tol("s2_rotor_dynamics_practical", 1e-7);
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

/// Biases on the velocities and rates too, with a latency of 2 steps. Both sides start the
/// `practical` filters (dirty derivatives, the composite law's ż filter) at the first
/// measurement, bias included, so that the filtered accelerations start at 0
/// (`ClosedLoop::initial_law_state_measured`, `Pmabc::initial_state_at`). Before 15 December
/// pmabc started them at the true initial state (â(0) = b/τ_f = −1 rad/s², φ_f(0) = g − 0.4
/// m/s², a transient the controller could not have computed) and the case differed by 0.36 of
/// β̂_θ2's scale (tools/reference/README.md, environment disagreement E2).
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

// The PID and SE(3) baselines (tools/reference/pmabc_ref_baselines.py, written from
// docs/scenarios.md, the README, `pmabc scenario print --explicit` and the doc comments of
// pmabc-core's control/pid.rs and control/se3.rs only; tools/reference/README.md, "Baselines
// pass"). Ten cases, ideal actuators, no sensors, the law evaluated at every RK stage:
// `*_quintic` (an S2-like position move with S2's sinusoid and the pickup at 0.7 s, 1 s),
// `*_circle` (traj_circle's circle with the heading along the velocity, 1 s), `*_s6_start`
// (the first 1.5 s of S6's figure-eight on plausible_k, no disturbances), `pid_steps`
// (set-point steps that put the PID at its thrust floor and tilt limit), `pid_steps_up` (at its
// thrust ceiling, no thrust left for F_xy) and `*_s1_recoil`
// (S1 without position references, the laws' attitude-only mode, with the full recoil).
// pmabc vs the reference on the 1 ms grid (`make_golden.sh --compare`), max |Δ|/max|column|:
// ≤ 8.3e-13 (`pid_steps`, Ω_Φ), 2.2e-13 (`pid_steps_up`), 5.7e-13 (`pid_quintic`), 3.5e-13 (`se3_quintic`), 1.9e-12
// (`se3_s6_start`, U₃), ≤ 5.7e-14 for the others; the reference against itself with its RK4
// sum re-associated (`roundoff_baselines.py CASE`) ≤ 4.4e-11 (`se3_s6_start`, ż, whose scale is
// only 1e-3 m/s; the others ≤ 3.1e-12). TOL_NEW = 1e-9 is 23× that worst drift, while a 0.1 %
// change of one gain moves a case by 4.9e-6 (τ_d) to 1.3e-3 (SE(3)'s ω_n), PX4's i-factor left
// out by 1.9e-3, its floor at 0 left out by 0.73, the other heading in either law's attitude
// inversion by 3.9e-2 and 0.21, and the anti-windup reading the acceleration limit alone
// instead of the produced acceleration (README disagreement B1, the reference's first reading)
// by 1.6e-2.

#[test]
fn pid_baseline_quintic_move_matches_the_reference() {
    check_tol("pid_quintic", TOL_NEW);
}

#[test]
fn se3_baseline_quintic_move_matches_the_reference() {
    check_tol("se3_quintic", TOL_NEW);
}

#[test]
fn pid_baseline_circle_with_velocity_yaw_matches_the_reference() {
    check_tol("pid_circle", TOL_NEW);
}

#[test]
fn se3_baseline_circle_with_velocity_yaw_matches_the_reference() {
    check_tol("se3_circle", TOL_NEW);
}

#[test]
fn pid_baseline_s6_start_matches_the_reference() {
    check_tol("pid_s6_start", TOL_NEW);
}

/// ψ, ψ̇ and U₄ of `se3_s6_start` are 0 in exact arithmetic (yaw reference 0, a symmetric
/// figure-eight, no yaw disturbance) and round-off only in floating point (≤ 1e-18 on both
/// sides), so their own max|value| is no scale: they are compared against 1 rad, 1 rad/s and
/// 0.01 N·m (U₄'s scale in the other SE(3) cases).
#[test]
fn se3_baseline_s6_start_matches_the_reference() {
    check_floor(
        "se3_s6_start",
        TOL_NEW,
        &[("psi", 1.0), ("dpsi", 1.0), ("u4", 0.01)],
    );
}

#[test]
fn pid_baseline_at_its_thrust_and_tilt_limits_matches_the_reference() {
    check_tol("pid_steps", TOL_NEW);
}

#[test]
fn pid_baseline_attitude_mode_with_recoil_matches_the_reference() {
    check_tol("pid_s1_recoil", TOL_NEW);
}

#[test]
fn se3_baseline_attitude_mode_with_recoil_matches_the_reference() {
    check_tol("se3_s1_recoil", TOL_NEW);
}

#[test]
fn pid_baseline_at_its_thrust_ceiling_matches_the_reference() {
    check_tol("pid_steps_up", TOL_NEW);
}

// golden6 pass (tools/reference/README.md, "golden6 pass"): what the reference did not cover
// before, written from docs/scenarios.md, docs/errata.md N6 and doc comments only, compared
// before any Rust was read.
// * `s1_fire_hold`: S1 (`corrected`, 1 s, payload at 0.2 / 0.5 s, recoil at 0.4 s) with
//   `[events] fire_hold = 0.05`: the estimates (β̂, ϱ̂, χ̂, β̂_z2) held over every step whose
//   start lies in [t_r, t_r + T_r + 0.05] = [0.4, 0.46] s. pmabc vs the reference 1.2e-12
//   (β̂_θ2); the reference against itself (`roundoff.py s1_fire_hold`) 1.8e-11. TOL_NEW is 55×
//   that, while no hold moves the case by 59 (χ̂_θ's scale), the window read half-open (the
//   step at 0.46 s not held) by 0.80, the hold decided per RK stage instead of per step by
//   0.57 and fire_hold = 0.0501 by 0.63 (`sensitivity_golden6.py`).
// * `s1_injection`: the same S1 with two `[[disturbances.injection]]` windows (inertial force,
//   body torque; one on [0.15003, 0.35007) s, one open-ended from 0.55002 s; edges between RK
//   stage times): 2.5e-13 (β̂_ψ1), the reference against itself 1.8e-11; TOL_NEW 57×, while no
//   injection or the injection evaluated at the step start instead of the stage times moves
//   the case by 2.0 (β̂_φ2), the torque read in the inertial frame by 0.64.
// * The baselines with rotor limits (`*_s1_rotor`: S1's attitude-only mode, the clamp
//   allocation; PID with the full recoil, SE(3) at severity 0.5, where the rotors saturate for
//   21 ms and it recovers; at the full severity it tumbles on both sides) and with noise-free
//   sensors (`*_quintic_sensors`: the quintic move, latency 2 samples, constant biases on
//   every group): pmabc vs the reference ≤ 5.7e-13 (Ω_Φ), the reference against itself
//   ≤ 3.4e-13; TOL_NEW. PID's rate integrators frozen while saturated (pid.rs step 5) are
//   exercised (7569 of the 24 000 RK stages of `pid_s1_rotor`); not freezing them moves it by 5.0e-2, ideal
//   actuators by 1.1, latency 1 instead of 2 or no biases by the amounts in the README.

#[test]
fn fire_hold_matches_the_reference() {
    check_tol("s1_fire_hold", TOL_NEW);
}

#[test]
fn force_torque_injections_match_the_reference() {
    check_tol("s1_injection", TOL_NEW);
}

#[test]
fn pid_baseline_with_rotor_limits_matches_the_reference() {
    check_tol("pid_s1_rotor", TOL_NEW);
}

#[test]
fn se3_baseline_with_rotor_limits_matches_the_reference() {
    check_tol("se3_s1_rotor", TOL_NEW);
}

#[test]
fn pid_baseline_with_sensor_latency_and_bias_matches_the_reference() {
    check_tol("pid_quintic_sensors", TOL_NEW);
}

#[test]
fn se3_baseline_with_sensor_latency_and_bias_matches_the_reference() {
    check_tol("se3_quintic_sensors", TOL_NEW);
}

// `pid_s1_thrust_priority` (PID, S1's attitude-only mode, rotor limits with the thrust-priority
// allocation, recoil severity 0.5; the full recoil tumbles it on both sides) and
// `se3_quintic_rate` (SE(3), the quintic move, sample-and-hold at 2 kHz with a latency of 1
// sample): pmabc vs the reference 7.7e-14 and 3.4e-13 (Ω_Φ); TOL_NEW. The first comparison of
// `pid_s1_thrust_priority` differed by 2e-3 from the first steps: the reference flagged its
// allocation as saturated when 4k·(U₁/(4k)) ≠ U₁ by an ulp, freezing PID's rate integrators
// at unsaturated stages (README golden6 pass, G1; the reference was wrong, pmabc right).

#[test]
fn pid_baseline_with_thrust_priority_allocation_matches_the_reference() {
    check_tol("pid_s1_thrust_priority", TOL_NEW);
}

#[test]
fn se3_baseline_under_sample_and_hold_matches_the_reference() {
    check_tol("se3_quintic_rate", TOL_NEW);
}

// Differential pass (tools/reference/README.md, "Differential pass (sampled sweep runs)"):
// runs of the paper sweep (examples/sweeps/paper.toml, seed 2025) frozen as golden cases, S1
// with the run's sampled values (payload mass, recoil severity and firing time off the step
// grid, the (45) amplitudes per axis and frequency, the controller model's ix, iy, iz, m_o,
// the initial φ, θ, the preset) at the sweep's dt = 2e-5 s; the payload events (sampled at
// 1.6–5.5 s) moved inside the horizon to off-grid times where the name says `payload`. The
// reference is tools/reference/differential.py's SampledClosedLoop (pmabc_ref.py with the
// controller model apart from the plant, per-axis amplitudes and the initial attitude).
//
// Tolerance, from the reference's own round-off drift on each case (`differential.py
// --roundoff`, max over columns of |Δ|/max|column|): `diff_abc_payload` 2.7e-13,
// `diff_practical_payload` 2.4e-11, `diff_practical` 1.9e-11: TOL_NEW = 1e-9 is ≥ 40× that.
// `corrected` flies the oracle sign of the β₂ of equal inertias (0 in the plant), whose
// estimates chatter about 0 once the DI term dominates, and a stage value of the chattering
// estimate that lands within round-off of 0 flips a sign (README "Differential pass"): the
// reference against itself drifts 2.1e-10 (`diff_corrected`, 1.5 s) and 4.4e-10
// (`diff_corrected_payload`, cut at 1.28 s, before its first such tie at 1.3 s), so these take
// TOL = 1e-8 (≥ 23×). pmabc against the reference: 1.7e-14, 2.5e-13, 2.0e-14, 5.1e-12 and
// 3.5e-12 in the order of the tests below. What the cases detect (the reference against
// itself with another reading of the docs, `differential.py --sensitivity`): the oracle mass
// sign against the whole mass error (m_p + Δm_o)/Δ_z instead of the payload m_p/Δ_z moves
// `diff_corrected` by 0.73 of β̂_z2's scale; the projection radii and nominal priors of the
// plant's inertias instead of the model's move every non-`abc` case by 1.5 to 2.1; a payload
// event at step round(t/dt) instead of ⌈t/dt⌉ (errata N12) moves `diff_practical_payload` by
// 0.38 and `diff_corrected_payload` by 1.3e-3; y_f(0) = the true m·g instead of the model's
// m_o·g (N4) moves `diff_practical_payload` by 4.2e-7: all ≥ 400× the tolerance.

#[test]
fn sampled_abc_run_with_off_grid_payload_events_matches_the_reference() {
    check_tol("diff_abc_payload", TOL_NEW);
}

#[test]
fn sampled_practical_run_with_off_grid_payload_events_matches_the_reference() {
    check_tol("diff_practical_payload", TOL_NEW);
}

#[test]
fn sampled_practical_run_matches_the_reference() {
    check_tol("diff_practical", TOL_NEW);
}

#[test]
fn sampled_corrected_run_matches_the_reference() {
    check_tol("diff_corrected", TOL);
}

#[test]
fn sampled_corrected_run_with_off_grid_payload_events_matches_the_reference() {
    check_tol("diff_corrected_payload", TOL);
}

// Dormand–Prince pass (golden8; tools/reference/README.md, "Dormand–Prince (golden8)"):
// `integrator = { kind = "dopri5", … }` against tools/reference/pmabc_ref_dopri5.py, which
// was written from the module docs of src/integrate.rs (the step control: accept iff the RMS
// norm over all 48 closed-loop slots is ≤ 1, fac = clamp(0.9·err^(−1/5), 0.2, 5), the guess
// kept between the per-dt calls and unchanged by a call's last step, the last step cut to
// land on t_{k+1}). Cases, S1 `abc` 0.6 s with the pickup, recoil and drop inside:
// `dopri5_s1_abc` (default rtol 1e-8, atol 1e-10; 6210 accepted / 7 rejected trial steps),
// `dopri5_s1_abc_offgrid` (rtol 1e-9, atol 1e-11, the recoil at 0.400037 s inside an interval
// and the payload events off the grid; 6462 / 22) and `dopri5_s1_abc_dt1ms` (dt = 1 ms, the
// default tolerances; 1346 / 14).
//
// Tolerance. pmabc vs the reference (`make_golden.sh --compare`, the block's loop): ≤ 1e-12 of
// each column's scale (see the README for each case). The reference against itself with every
// weighted sum of the tableau re-associated (`pmabc_ref_dopri5.py --roundoff CASE`): ≤ 3.9e-13,
// with the same sequence of accept/reject and last-step decisions; a step-size sequence that
// differs in the last digits only moves the solution by the change of the local error, far
// below the tolerance. The decisions are robust: every trial step's err is ≥ 1.2e3 times its
// own round-off change away from 1 (`--roundoff`: smallest |err − 1|/|Δerr|), and every
// computed guess is ≥ 1e-3·(t₁ − t) away from the remainder it is compared with (`--margins`;
// a guess still exactly dt is compared on the same bits by both sides). TOL_DOPRI = 2e-11 is
// ≥ 20× the largest of these measured differences, while one constant of the step control
// read otherwise moves the cases (`--sensitivity`): safety 0.8 by 8.2e-9 … 2.3e-8, exponent
// 1/4 by 4.1e-9 … 5.5e-9, the norm over the reference's 26 used slots instead of 48 by
// 7.5e-9 … 2.2e-8, the guess updated by a call's last step by 7.0e-10 … 2.1e-8, facmax 10 by
// 8.3e-9 (offgrid; 0 in the others: no step wants to grow 5× there), facmin 0.1 by 1.2e-10
// (dt1ms; 0 in the others): all ≥ 5× TOL_DOPRI in at least one case.

/// Agreement required of the Dormand–Prince cases (the block comment above).
const TOL_DOPRI: f64 = 2e-11;

#[test]
fn dopri5_s1_abc_matches_the_reference() {
    check_tol("dopri5_s1_abc", TOL_DOPRI);
}

#[test]
fn dopri5_with_an_off_grid_recoil_and_payload_matches_the_reference() {
    check_tol("dopri5_s1_abc_offgrid", TOL_DOPRI);
}

#[test]
fn dopri5_at_dt_1ms_matches_the_reference() {
    check_tol("dopri5_s1_abc_dt1ms", TOL_DOPRI);
}

/// The reference, from the documented rules, stops `corrected` S1 at t = 0: the oracle DI
/// sign of the zero β₂ estimates is discontinuous at β̂₂ = 0 = β₂, the error estimate of the
/// first step shrinks only like h (err ≈ 1e8 at h = dt), and after six rejections (factor 0.2
/// each) the guess is below 1e-4·dt. pmabc must stop the same way, at the first interval.
#[test]
fn dopri5_stops_corrected_s1_at_its_first_interval_as_the_reference_does() {
    let path = golden_dir().join("s1_corrected.toml");
    let text = std::fs::read_to_string(&path).expect("s1_corrected.toml");
    let text = text.replacen(
        "integrator = \"rk4\"",
        "integrator = { kind = \"dopri5\" }",
        1,
    );
    let cfg = Scenario::from_toml(&text)
        .expect("valid")
        .resolve()
        .expect("valid");
    let r = run(&cfg, &mut []).expect("valid settings");
    assert_eq!(
        r.status,
        pmabc_sim::runner::ExitStatus::IntegratorFailure { t: 0.0 }
    );
    assert_eq!(r.steps, 0);
}

// golden9 pass (tools/reference/README.md, "Remaining gaps (golden9)"): the reference's
// remaining deterministic gaps, tools/reference/pmabc_ref_gap9.py. Several recoil shots with
// the fire-control hold (`gap9_hold_*`: S1 `corrected`, 1 s, fire_hold = 0.05 s; two shots
// whose hold windows overlap, a window inside another followed by one after a gap (a single
// gun with its translational kick), and a severity-0 shot, which still holds), PID's
// rate-integrator limit (`gap9_pid_rate_int_lim`: S1's attitude-only mode, rate_int_lim =
// 1 rad/s² and body-torque injections that need up to 9.4 rad/s², so the rate integrators sit
// at their limits at 40 547 of the 120 000 channel-stages and must unwind when the torque
// reverses), and the baselines with first-order
// rotor lag (`gap9_pid_rotor_dynamics`, `gap9_se3_rotor_dynamics`: pid_quintic's move, τ_m =
// 20, 20, 30, 20 ms, the rotor speeds compared too) and with deterministic wind
// (`gap9_se3_wind`: s2_wind's mean, sine, gust, linear drag and r_cp on se3_quintic's move).
//
// Tolerance TOL_NEW = 1e-9 of each column's scale, from the reference's own drift with its RK4
// sum re-associated (`tools/reference/roundoff_gap9.py CASE`, max over columns of
// |Δ|/max|column|, 1 ms grid): 3.2e-11 (`gap9_hold_overlap`, β̂_ψ1), 1.0e-11 (`_nested`),
// 2.6e-11 (`_severity0`), 7.7e-14 (`gap9_pid_rate_int_lim`), 1.5e-11
// (`gap9_pid_rotor_dynamics`, u4_applied), 8.2e-13 (`gap9_se3_rotor_dynamics`), 2.8e-13
// (`gap9_se3_wind`): TOL_NEW is ≥ 31× each. pmabc against the reference (`make_golden.sh
// --compare`, its last block): 1.9e-12, 7.2e-13, 2.1e-12, 7.7e-14, 1.3e-12, 2.8e-13, 1.4e-13 in
// that order. The limit's reading where pid.rs's doc was silent (the contribution of the
// clamped stage state instead of the stage's state as it is) moves `gap9_pid_rate_int_lim` by 2.9e-7,
// a limit on the contribution only (the state winding on) by 7.9e-2: both fail. Other readings
// (`tools/reference/sensitivity_gap9.py`, the reference against itself): the first shot's
// window only 0.69 (`_overlap`), overlapping windows merged with the later window's end 2.0
// (`_nested`), a severity-0 shot holding nothing 0.65 (`_severity0`), ideal actuators instead
// of the rotor lag 1.5 / 1.1, equal τ_m 1.7 / 1.2, no wind 0.80, no r_cp 0.79. Mutations of
// pmabc (reverted) and the cases they fail are listed in the README section.

#[test]
fn two_shots_with_overlapping_hold_windows_match_the_reference() {
    check_tol("gap9_hold_overlap", TOL_NEW);
}

#[test]
fn a_hold_window_inside_another_matches_the_reference() {
    check_tol("gap9_hold_nested", TOL_NEW);
}

#[test]
fn a_severity_zero_shot_still_holds_as_the_reference() {
    check_tol("gap9_hold_severity0", TOL_NEW);
}

#[test]
fn pid_rate_integrators_at_their_limit_match_the_reference() {
    check_tol("gap9_pid_rate_int_lim", TOL_NEW);
}

#[test]
fn pid_baseline_with_rotor_dynamics_matches_the_reference() {
    check_tol("gap9_pid_rotor_dynamics", TOL_NEW);
}

#[test]
fn se3_baseline_with_rotor_dynamics_matches_the_reference() {
    check_tol("gap9_se3_rotor_dynamics", TOL_NEW);
}

#[test]
fn se3_baseline_in_deterministic_wind_matches_the_reference() {
    check_tol("gap9_se3_wind", TOL_NEW);
}

// golden10 pass (tools/reference/README.md, "PID velocity-integrator limits (golden10)"):
// PID's velocity-integrator limits, which pid.rs documents (golden10) as limits of the *state*
// ∫e_v (±g/K_i,z, ±acc_xy_max/K_i,xy; stopped there while the rate points outwards, clamped
// after every step, the contribution K_i times the stage's state as it is), as PX4's
// PositionControl constrains its vertical integrator state to ±g. The reference
// (tools/reference/pmabc_ref_baselines.py, READINGS["vel_int"] = "state") follows that doc.
// `gap10_pid_vel_int_lim_z`: S1's attitude-only mode, 4 s, −20 N on z on [0.10003, 3.00007) s,
// default gains: K_i,z∫e_v,z reaches g at 2.383 s and sits there (27 887 RK stages stopped)
// until the force ends, then unwinds. `gap10_pid_vel_int_lim_x`: an S2-like position case, 5 s,
// vel_i_xy = 4, −4.5 N on x throughout plus −4.5 N on [2.70003, 3.70007) s while a quintic move
// to x = −6 m accelerates towards −x (without such a feed-forward acceleration the tracking
// anti-windup alone keeps the horizontal integrator inside its limit, README): the x integrator
// is stopped at its limit at 9 265 RK stages, with the acceleration limit active at 89 751.
//
// Tolerance. The reference against itself with its RK4 sum re-associated
// (`pmabc_ref_baselines.py --drift CASE`, max over the golden columns of |Δ|/max|column|, 1 ms
// grid): 7.7e-14 (`_z`, Ω_Φ), 5.5e-13 (`_x`, Ω_Φ); pmabc against the reference
// (`make_golden.sh --compare`, its last block): 7.7e-14 (`_z`, Ω_Φ), 5.5e-13 (`_x`, Ω_Φ).
// The other readings (`--drift CASE vel_int=…`): the contribution limited and the state winding
// on (the reference's reading until golden10) moves `_z` by 6.5e-2 (ż) and `_x` by 2.0e-2 (y);
// the contribution of the clamped stage state (the analogue of golden9's first rate-integrator
// reading) moves `_x` by 2.1e-7 (U₂) but `_z` by only 6.8e-10 (ż: in the one step that reaches
// the limit two stages lie beyond L by a chord, K_i,z·(s − L) ≤ 9.3e-5 m/s², weighted 1/3 and
// 1/6: Δż ≈ 1.8e-9 m/s), below TOL_NEW. So both use TOL_GAP10 = 1e-10: 1300× (`_z`) and 180×
// (`_x`) their drift, 6.8× below the clamped-stage reading in `_z`, 2100× in `_x`.

/// Agreement required of the golden10 cases (the block comment above).
const TOL_GAP10: f64 = 1e-10;

#[test]
fn pid_vertical_velocity_integrator_at_its_limit_matches_the_reference() {
    check_tol("gap10_pid_vel_int_lim_z", TOL_GAP10);
}

#[test]
fn pid_horizontal_velocity_integrator_at_its_limit_matches_the_reference() {
    check_tol("gap10_pid_vel_int_lim_x", TOL_GAP10);
}

// golden11 pass (tools/reference/README.md, "golden11"): the last deterministic combinations,
// the reference tools/reference/pmabc_ref_gap11.py (written from docs/scenarios.md, the errata
// and doc comments only). Shots on the step of a payload event: `gap11_shot_pickup` (a
// single-gun shot with its translational kick and the pick-up both at 0.2 s, a grid time: the
// hold, the new mass and the pulse start at the start of step 2000; the mass estimate is held
// while the mass jumps) and `gap11_shot_drop` (a shot and the drop both at 0.50003 s, off the
// grid: both act from step 5001); `gap11_fire_hold0` (fire_hold = 0: by docs/scenarios.md the
// hold runs "from each shot's start until fire_hold after its pulse ends", so it covers the
// pulse, the 100 steps starting in [0.40003, 0.41003] s, neither none nor one step). PID's
// velocity integrators at their limits: `gap11_pid_vel_int_lim_y` (golden10's x case mirrored
// onto +y), `gap11_pid_vel_int_lim_xy` (x at −L and y at +L together: one limit per axis, pid.rs
// step 2, not a disc) and `gap11_pid_vel_int_lim_z_thrust` (golden10's z case with another −25 N
// on [2.60003, 2.90007) s: F_z saturates at thrust_max while the integrator sits at g, so the
// vertical clamping and the stop at the limit act at the same 8 543 stages). The baselines with
// rotor lag and the thrust-priority allocation (`gap11_pid_rotor_thrust_priority`: pid_quintic's
// move; `gap11_se3_rotor_thrust_priority`: S1's attitude-only mode with the recoil at severity
// 0.3), with wind and rotor lag together (`gap11_{pid,se3}_wind_rotor`) and with quadratic drag
// (`gap11_{pid,se3}_quadratic_drag`).
//
// Tolerance TOL_NEW = 1e-9 of each column's scale, from the reference's own drift with its RK4
// sum re-associated (`pmabc_ref_gap11.py --drift CASE`, max over columns of |Δ|/max|column|, 1
// ms grid), listed with pmabc's agreement in the README section; TOL_NEW is ≥ 12× each drift
// (the shot cases drift most, ≤ 8.0e-11, β̂_ψ1). The three velocity-integrator cases take
// golden10's TOL_GAP10 = 1e-10 (their drift 5.5e-13, 5.6e-13, 1.5e-13, so ≥ 180×), since the
// contribution of the clamped stage state moves `_y` by only 3.8e-9 (38× TOL_GAP10, 3.8×
// TOL_NEW); the disc reading of the limits moves `_xy` by 0.56 (ż) and `_y` by 5.0e-2.
// `gap11_pid_rotor_thrust_priority` uses TOL_GAP11_TP = 1e-7: when the thrust-priority factor
// puts a rotor on Ω_min = 0, Ω² = a + λd is 0 only up to a few ulps of Ω² ~ 1e7 rad²/s² (1.5e-8
// at Ω_max²), and the rotor's target speed is the square root of that residue, up to ~1e-4
// rad/s, 1.6e-8 of the rotor speeds' scale (6.3e3 rad/s): 112 allocated rotors in this case get
// such a residue (587 an exact 0). A one-ulp change of every factor λ < 1 (`--drift CASE
// tp_rounding=ulp`) moves the case by 2.6e-8 (U₂); pmabc agrees to 4.0e-9. TOL_GAP11_TP is 3.8×
// that experiment and 6e6× below the clamp allocation's distance (0.62).

#[test]
fn a_shot_on_the_pick_up_step_matches_the_reference() {
    check_tol("gap11_shot_pickup", TOL_NEW);
}

#[test]
fn a_shot_on_the_drop_step_matches_the_reference() {
    check_tol("gap11_shot_drop", TOL_NEW);
}

#[test]
fn a_zero_fire_hold_holds_over_the_pulse_as_the_reference() {
    check_tol("gap11_fire_hold0", TOL_NEW);
}

#[test]
fn pid_y_velocity_integrator_at_its_limit_matches_the_reference() {
    check_tol("gap11_pid_vel_int_lim_y", TOL_GAP10);
}

#[test]
fn pid_x_and_y_velocity_integrators_at_their_limits_at_once_match_the_reference() {
    check_tol("gap11_pid_vel_int_lim_xy", TOL_GAP10);
}

#[test]
fn pid_z_velocity_integrator_at_its_limit_while_the_thrust_saturates_matches_the_reference() {
    check_tol("gap11_pid_vel_int_lim_z_thrust", TOL_GAP10);
}

/// Agreement required of `gap11_pid_rotor_thrust_priority` (the block comment above).
const TOL_GAP11_TP: f64 = 1e-7;

#[test]
fn pid_baseline_with_rotor_dynamics_and_thrust_priority_matches_the_reference() {
    check_tol("gap11_pid_rotor_thrust_priority", TOL_GAP11_TP);
}

#[test]
fn se3_baseline_with_rotor_dynamics_and_thrust_priority_matches_the_reference() {
    check_tol("gap11_se3_rotor_thrust_priority", TOL_NEW);
}

#[test]
fn pid_baseline_in_wind_with_rotor_dynamics_matches_the_reference() {
    check_tol("gap11_pid_wind_rotor", TOL_NEW);
}

#[test]
fn se3_baseline_in_wind_with_rotor_dynamics_matches_the_reference() {
    check_tol("gap11_se3_wind_rotor", TOL_NEW);
}

#[test]
fn pid_baseline_with_quadratic_drag_matches_the_reference() {
    check_tol("gap11_pid_quadratic_drag", TOL_NEW);
}

#[test]
fn se3_baseline_with_quadratic_drag_matches_the_reference() {
    check_tol("gap11_se3_quadratic_drag", TOL_NEW);
}

// golden12 pass (tools/reference/README.md, "golden12"): the last deterministic gaps, the
// reference tools/reference/pmabc_ref_gap12.py (written from docs/scenarios.md, the errata and
// doc comments only; every case compared before any Rust body was read). Shots whose pulses
// overlap: `gap12_pulses_overlap` (S1 `corrected`, 0.6 s; four shots, A, B and C overlapping
// pairwise and all three on [0.41003, 0.41503] s, D nested inside A and B, B a single gun with
// its translational kick; up to three pulses at once at 281 RK-stage evaluations) and
// `gap12_pulses_overlap_hold` (the same with fire_hold = 0.05 s: held over the union of the
// windows, 700 steps); `gap12_fire_hold0_shots` (fire_hold = 0 with four shots: a single gun at
// 0.25003 s, two 8 ms apart whose pulse windows overlap and merge, one 7 steps after the merged
// end; 380 held steps, the 70 steps of the gap not held). The baselines with per-rotor
// efficiencies (0.95, 1.0, 0.9, 0.8), which the controller does not know: `gap12_{pid,se3}_
// efficiency` (rotor_limited, clamp; no rotor limit reached, so the efficiency is the only
// actuator effect) and `gap12_{pid,se3}_rotor_efficiency` (with rotor lag, τ_m = 20, 20, 30, 20
// ms), a gentle quintic move in 0.6 s. The thrust-priority allocation with Ω_min = 2000 rad/s
// > 0: `gap12_tp_omega_min` (S3 under `corrected`: a rotor on Ω_min² at 320 allocations, at the
// start and in the recoil) and `gap12_pid_tp_omega_min` (PID on pid_steps' set-points, 0.6 s:
// a rotor on Ω_min² at 6 358 allocations, U₁ clamped up to 4kΩ_min² = 2.38 N at 3 900 of them),
// and `gap12_pid_rotor_tp_omega_min`, the same with rotor lag (7 437 allocations on Ω_min²).
//
// Tolerance TOL_NEW = 1e-9 of each column's scale. The reference against itself with its RK4
// sum re-associated (`pmabc_ref_gap12.py --drift CASE`, max over columns of |Δ|/max|column|, 1
// ms grid): 1.7e-12, 1.2e-11, 3.0e-12 (the shot cases), 2.2e-14, 2.4e-14, 1.2e-13, 2.8e-13 (the
// efficiency cases), 3.4e-12, 4.0e-13 and 8.8e-14 (the Ω_min cases), so TOL_NEW is ≥ 85× each
// drift; pmabc agrees to ≤ 8.4e-13 (README). Under rotor lag, a rotor that the thrust-priority
// factor puts on its lower bound is commanded √(Ω_min² + a few ulps), smooth in the residue,
// where with Ω_min = 0 it got the square root of the residue itself (golden11's D1, hence its
// TOL_GAP11_TP): one ulp in every factor λ < 1 (`--drift CASE tp_rounding=ulp`) moves
// `gap12_pid_rotor_tp_omega_min` by 7.3e-15, while the same case at Ω_min = 0 drifts by 6.6e-9
// with its RK4 sum re-associated and by 2.6e-7 under the ulp change; so TOL_NEW here. The
// features moved (`--drift CASE READING=VALUE`): only the first shot 1.1 / 0.98 / 1.1;
// fire_hold = 0 read as no hold or one step 21; the efficiencies ignored 3.8, 1.4, 3.7, 2.2;
// Ω_min = 0 1.6 (PMABC), 3.0 and 1.3 (PID): all ≥ 9.8e8× TOL_NEW.

#[test]
fn overlapping_and_nested_recoil_pulses_match_the_reference() {
    check_tol("gap12_pulses_overlap", TOL_NEW);
}

#[test]
fn overlapping_and_nested_recoil_pulses_with_fire_hold_match_the_reference() {
    check_tol("gap12_pulses_overlap_hold", TOL_NEW);
}

#[test]
fn a_zero_fire_hold_with_several_shots_matches_the_reference() {
    check_tol("gap12_fire_hold0_shots", TOL_NEW);
}

#[test]
fn pid_baseline_with_rotor_efficiencies_matches_the_reference() {
    check_tol("gap12_pid_efficiency", TOL_NEW);
}

#[test]
fn se3_baseline_with_rotor_efficiencies_matches_the_reference() {
    check_tol("gap12_se3_efficiency", TOL_NEW);
}

#[test]
fn pid_baseline_with_rotor_efficiencies_and_rotor_lag_matches_the_reference() {
    check_tol("gap12_pid_rotor_efficiency", TOL_NEW);
}

#[test]
fn se3_baseline_with_rotor_efficiencies_and_rotor_lag_matches_the_reference() {
    check_tol("gap12_se3_rotor_efficiency", TOL_NEW);
}

#[test]
fn thrust_priority_with_a_positive_omega_min_matches_the_reference() {
    check_tol("gap12_tp_omega_min", TOL_NEW);
}

#[test]
fn pid_baseline_with_thrust_priority_and_a_positive_omega_min_matches_the_reference() {
    check_tol("gap12_pid_tp_omega_min", TOL_NEW);
}

#[test]
fn pid_baseline_with_rotor_lag_thrust_priority_and_a_positive_omega_min_matches_the_reference() {
    check_tol("gap12_pid_rotor_tp_omega_min", TOL_NEW);
}

// golden13 pass (tools/reference/README.md, "golden13"): a sensor group on its own clock
// (`sample_hz` and `latency` inside a group's table), the reference
// tools/reference/pmabc_ref_gap13.py (written from docs/scenarios.md, the sensors.rs module doc
// and the env.rs doc comments only; every case compared before any Rust body was read); no
// noise, no bias walk. `gap13_s2_position_fix` (S2 under `corrected`, 1.2 s: a 200 Hz position
// fix one sample late, i.e. x(t_j) held 5 ms and seen 5 ms late) and `_bias` (the same with a
// constant 1 cm bias on the fix, under `practical`: a bias with the oracle accelerations is
// refused); `gap13_s1_group_beside_clock` (S1: `[sensors] sample_hz = 1000, latency = 1` for
// position, velocity and rate, the attitude on its own 500 Hz clock 2 of its samples late);
// `gap13_s1_group_rate_hz` (S1: a 1 kHz sample-and-hold controller, the rates on a 400 Hz
// clock, so every other rate sample falls between two controller samples and is read at the
// next one); `gap13_s1_group_step_clock` (S1: the rates on a 10 kHz = 1/dt clock, the sample at
// each step's start held over its RK stages instead of each stage's rate).
//
// Tolerance TOL_NEW = 1e-9 of each column's scale. The reference against itself with its RK4
// sum re-associated (`pmabc_ref_gap13.py --drift CASE`, max over columns of |Δ|/max|column|, 1
// ms grid): 3.4e-12, 9.9e-12, 1.0e-12, 4.4e-12, 2.1e-12, so TOL_NEW is ≥ 100× each drift; pmabc
// agrees to ≤ 4.9e-13 (README). The feature moved (`--drift CASE READING=VALUE`): the group's
// clock ignored (the group back in the section's model) 2.0, 2.0, 2.0, 2.0, 2.0; the sample
// not held (the stage's true state plus the bias) 2.0, 2.0, 2.7, 2.0, 2.0; the group's latency
// 0: 2.0, 0.67, 2.0; a controller sample not reading the group's sample of the same instant
// 0.88; the group's bias dropped 2.3: all ≥ 6.7e8× TOL_NEW.

#[test]
fn a_position_fix_on_its_own_clock_matches_the_reference() {
    check_tol("gap13_s2_position_fix", TOL_NEW);
}

#[test]
fn a_biased_position_fix_on_its_own_clock_matches_the_reference() {
    check_tol("gap13_s2_position_fix_bias", TOL_NEW);
}

#[test]
fn a_group_clock_beside_the_sensors_clock_with_latency_matches_the_reference() {
    check_tol("gap13_s1_group_beside_clock", TOL_NEW);
}

#[test]
fn a_group_clock_under_a_sample_and_hold_controller_matches_the_reference() {
    check_tol("gap13_s1_group_rate_hz", TOL_NEW);
}

#[test]
fn a_group_clocked_at_the_step_matches_the_reference() {
    check_tol("gap13_s1_group_step_clock", TOL_NEW);
}

// golden14 pass (tools/reference/README.md, "golden14"): the DI accelerations from Levant's
// first-order robust exact differentiator of φ̇, θ̇, ψ̇, ż (`accel = { kind = "levant",
// lipschitz = L }`, docs/errata.md N19), the reference tools/reference/pmabc_ref_gap14.py
// (written from N19, the differentiator.rs module doc, the `AccelSource::Levant` doc and the
// spec §2.3/§6.3 only; every case compared before any Rust body was read).
// `gap14_s1_levant_sev03` (S1 under `corrected`, L = 1000, recoil severity 0.3, 0.6 s, payload
// at 0.2 / 0.5 s), `gap14_s1_levant_practical_sev03` (the same under `practical`, Levant in
// place of its dirty derivative) and `gap14_s1_levant_1e4` (S1 under `corrected`, full recoil,
// L = 1e4).
//
// Tolerance TOL_NEW = 1e-9 of each column's scale. The reference against itself with its RK4
// sum re-associated (`pmabc_ref_gap14.py --drift CASE`, max over columns of |Δ|/max|column|, 1
// ms grid): 1.5e-13, 1.8e-13, 2.3e-13, so TOL_NEW is ≥ 4000× each drift; pmabc agrees to
// ≤ 7.6e-14 (README). No sign of z₀ − f differs between the two reference runs: it is exactly
// 0 only in the first two stages (z₀(0) = f(0) = 0), else never closer to 0 than 3.3e-12
// (rad/s, m/s), ≥ 3000× the two sides' difference in the rates (the discrete differentiator
// chatters across z₀ = f at a margin far above round-off). The readings moved (`--drift CASE
// READING=VALUE`): sgn(0) = +1 instead of 0 (decides the first stage, z₀(0) = f(0)) 0.92, 1.1,
// 2.0; ż₀ instead of z₁ as the estimate 2.9, 3.9, 3.0; L·1.001 1.2, 1.3, 0.26; the mass DI's
// z̈ from the plant instead of the differentiator 0.22, 0 (no mass DI under `practical`, N5),
// 0.25: all ≥ 2e8× TOL_NEW.
// Not golden: the same cases at L = 1000 with the full recoil (tools/reference/extra/): there
// pmabc and the reference differ by 1.3e-7 / 1.5e-7 (β̂_θ2, t ≈ 0.407 s), and the reference
// against itself by 1.8e-7 / 3.4e-7: the closed loop itself amplifies round-off by ~1e7 in the
// recoil, so no tolerance 10× above that drift would still test anything.

#[test]
fn levant_accelerations_match_the_reference() {
    check_tol("gap14_s1_levant_sev03", TOL_NEW);
}

#[test]
fn levant_accelerations_under_practical_match_the_reference() {
    check_tol("gap14_s1_levant_practical_sev03", TOL_NEW);
}

#[test]
fn levant_accelerations_with_a_larger_lipschitz_bound_match_the_reference() {
    check_tol("gap14_s1_levant_1e4", TOL_NEW);
}

// golden15 pass (tools/reference/README.md, "golden15"): sensor-group clocks beyond golden13 and
// Levant beyond S1, the reference tools/reference/pmabc_ref_gap15.py (golden13's and golden14's
// models together, written from the same docs only; every case compared before any Rust body
// was read). `gap15_s1_group_faster_than_rate_hz` (S1: a 400 Hz sample-and-hold controller, the
// rates on a 1 kHz clock: 2 or 3 rate samples per controller period, only the latest read, 120
// controller samples read one 0.5 ms old); `gap15_s1_group_latency_rate_hz` (S1: a 500 Hz
// controller, the attitude on a 1 kHz clock 3 of its own samples = 3 ms late, not 3 controller
// samples); `gap15_s2_groups_practical` (S2, 1.2 s: position 50 Hz one sample late, attitude
// 500 Hz two samples late, rates on the step's clock, velocity in the section's model, each
// with a constant bias; `practical`); `gap15_s2_groups_levant` (the same under `corrected` with
// Levant, L = 1e4); `gap15_s2_levant` (S2 with Levant, L = 1e4, a 1 kg pickup at 0.7 s);
// `gap15_s3_levant` (S3: rotor limits, recoil 0.1; Levant, L = 1e3); `gap15_s1_levant_rate_group`
// (S1, Levant L = 1e3, recoil 0.3, the rates on a 2 kHz clock one sample late: the
// differentiators see the held, delayed rates); `gap15_s1_levant_rate_hz` (the same Levant case
// under a 1 kHz sample-and-hold controller: the differentiators integrated at dt with the
// measurement held; written after some Rust had been read, README).
//
// Tolerance TOL_NEW = 1e-9 of each column's scale. The reference against itself with its RK4
// sum re-associated (`pmabc_ref_gap15.py --drift CASE`, max over columns of |Δ|/max|column|, 1
// ms grid), in the order above: 1.5e-11, 3.4e-11, 1.9e-12, 1.8e-12, 1.9e-12, 2.1e-13, 3.8e-13,
// 2.7e-13,
// so TOL_NEW is ≥ 29× each drift (the two `rate_hz` cases: β̂_ψ2, whose scale is 1e-4 of
// β̂_ψ1's); pmabc agrees to ≤ 1.8e-12 (README). The readings moved (`--drift CASE
// READING=VALUE`): a controller sample not reading the group's sample of the same instant 2.0,
// the group's clock ignored 2.0, 0.73, 1.8, 1.3, 2.8 (the five cases with groups); the group's
// latency 0 (`_latency_rate_hz`) 0.73, read as 3 controller samples 2.0; the biases dropped 1.7,
// 1.2; Levant on the true rates
// instead of the measured ones 1.4, 0.76; sgn(0) = +1, the mass DI's z̈ from the plant, L·1.001:
// README; all ≥ 1.4e8× TOL_NEW.
// One difference outside these tests (README, golden15 disagreement D1): under `rate_hz` the
// reference logs, at a step between two controller samples, Ω_Φ of a fresh law evaluation
// where pmabc logs the held command's Ω_Φ; the golden rows are all controller samples (every 50
// steps at 400 Hz, every 100 at 500 Hz), so only the `#max` scale of `omega_phi` in the two
// `rate_hz` cases is the reference's (1570 / 1544 rad/s against pmabc's 1391).

#[test]
fn a_group_clock_faster_than_the_controller_matches_the_reference() {
    check_tol("gap15_s1_group_faster_than_rate_hz", TOL_NEW);
}

#[test]
fn a_group_latency_under_a_sample_and_hold_controller_matches_the_reference() {
    check_tol("gap15_s1_group_latency_rate_hz", TOL_NEW);
}

#[test]
fn several_biased_groups_on_their_own_clocks_match_the_reference() {
    check_tol("gap15_s2_groups_practical", TOL_NEW);
}

#[test]
fn several_biased_groups_with_levant_accelerations_match_the_reference() {
    check_tol("gap15_s2_groups_levant", TOL_NEW);
}

#[test]
fn levant_accelerations_on_the_position_loop_match_the_reference() {
    check_tol("gap15_s2_levant", TOL_NEW);
}

#[test]
fn levant_accelerations_under_rotor_limits_match_the_reference() {
    check_tol("gap15_s3_levant", TOL_NEW);
}

#[test]
fn levant_accelerations_of_a_clocked_delayed_rate_group_match_the_reference() {
    check_tol("gap15_s1_levant_rate_group", TOL_NEW);
}

#[test]
fn levant_accelerations_under_a_sample_and_hold_controller_match_the_reference() {
    check_tol("gap15_s1_levant_rate_hz", TOL_NEW);
}
