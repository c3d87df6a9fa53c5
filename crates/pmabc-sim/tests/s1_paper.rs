//! Scenario S1, the paper's study (spec §4.1): the claims M1-M8 and M11 for `Corrected`
//! against ABC, the expectations the spec states for ABC, `Faithful` and `Literal`, and
//! agreement with the independent reference implementation's numbers (spec §7).
//!
//! Tolerances against §7: the spec asks for agreement "within a few per cent"; the §7 values
//! are printed with two significant figures, so each comparison allows the printed rounding
//! (half a unit in the last digit) plus 5 %.

mod common;
use common::*;
use pmabc_core::control::Preset;
use pmabc_sim::claims::{m11, s1_claims, Outcome};

fn s1(p: Preset) -> Outcome {
    outcome(&with_preset(config("S1"), p))
}

#[test]
fn corrected_meets_every_gated_claim_and_abc_behaves_as_the_spec_says() {
    let pm = s1(Preset::Corrected);
    let abc = s1(Preset::Abc);
    for c in s1_claims("corrected", &pm, &abc, true) {
        if c.gate {
            assert!(c.pass, "{} failed: {} (value {})", c.id, c.metric, c.value);
        }
    }
    let a = &abc.metrics;
    // ABC: M3 at most 2 of 8 (spec: 1), overshoot of the mass estimate above 30 % (spec 73 %),
    // leaves the convex set at the recoil (spec: max f = +0.20), never resettles after it.
    assert!(a.params_converged <= 2, "{}", a.params_converged);
    assert!(a.mass_events[0].overshoot > 0.3);
    assert!(a.max_f[0] > 0.0, "ABC stays inside the set: {:?}", a.max_f);
    assert!(a.recoil_events[0].settle.is_none());
    // M9 is reported, not gated: with Table 2 gains it is expected to fail (spec §5).
    assert!(pm.metrics.rho_rms > 0.3 && pm.metrics.rho_rms < 1.0);
}

#[test]
fn corrected_and_abc_agree_with_the_reference_implementation() {
    let p = s1(Preset::Corrected).metrics;
    let a = s1(Preset::Abc).metrics;
    // spec §7, Corrected column.
    assert_eq!(p.params_converged, 8);
    assert!(close(p.param_error, 0.11, 0.10), "M4 {}", p.param_error);
    assert!(
        close(p.mass_events[0].t90.unwrap(), 0.13, 0.09),
        "t90 pick {:?}",
        p.mass_events[0].t90
    );
    assert!(
        close(p.mass_events[1].t90.unwrap(), 0.10, 0.10),
        "t90 drop {:?}",
        p.mass_events[1].t90
    );
    assert!(
        close(p.mass_events[0].overshoot, 0.07, 0.12),
        "overshoot {}",
        p.mass_events[0].overshoot
    );
    assert!(
        close(p.mass_events[0].max_abs_ez, 0.025, 0.07),
        "M6 {}",
        p.mass_events[0].max_abs_ez
    );
    assert!(
        close(p.mass_events[1].max_abs_ez, 0.027, 0.07),
        "M6 {}",
        p.mass_events[1].max_abs_ez
    );
    assert!(close(p.recoil_events[0].peak_phi, 0.037, 0.07));
    assert!(close(p.recoil_events[0].settle.unwrap(), 0.19, 0.08));
    assert!(close(p.rms_att[0], 6.6e-5, 0.06), "M2 {}", p.rms_att[0]);
    assert!(close(p.rho_rms, 0.74, 0.06));
    // ABC column.
    assert_eq!(a.params_converged, 1);
    assert!(close(a.param_error, 11.3, 0.06), "ABC M4 {}", a.param_error);
    assert!(close(a.mass_events[0].t90.unwrap(), 0.21, 0.08));
    assert!(close(a.mass_events[1].t90.unwrap(), 0.22, 0.08));
    assert!(close(a.mass_events[0].overshoot, 0.73, 0.06));
    assert!(close(a.mass_events[0].max_abs_ez, 0.069, 0.06));
    assert!(close(a.mass_events[1].max_abs_ez, 0.078, 0.06));
    assert!(close(a.recoil_events[0].peak_phi, 0.022, 0.08));
    assert!(close(a.rms_att[0], 2.2e-3, 0.07));
    assert!(close(a.max_f[0], 0.20, 0.08), "ABC max f {}", a.max_f[0]);
    assert!(close(a.rho_rms, 0.82, 0.06));
}

#[test]
fn faithful_misses_m5_and_m6_as_the_spec_says() {
    let f = s1(Preset::Faithful);
    let abc = s1(Preset::Abc);
    assert!(f.status.is_ok());
    let claims = s1_claims("faithful", &f, &abc, false);
    let get = |id: &str| claims.iter().find(|c| c.id == id).unwrap().pass;
    assert!(
        !get("M5"),
        "Faithful's mass estimate should be slower than ABC's"
    );
    assert!(
        !get("M6"),
        "Faithful's altitude deviation should exceed the threshold"
    );
    assert!(
        !get("M3"),
        "Faithful converges only 2/8 parameters at 0.1 s"
    );
    let m = &f.metrics;
    // spec §7 Faithful column: 2/8, M4 0.31, t90 0.40/0.69 s, overshoot 58 %, M6 0.149/0.251 m.
    assert_eq!(m.params_converged, 2);
    assert!(close(m.param_error, 0.31, 0.08), "M4 {}", m.param_error);
    assert!(close(m.mass_events[0].t90.unwrap(), 0.40, 0.07));
    assert!(close(m.mass_events[1].t90.unwrap(), 0.69, 0.06));
    assert!(close(m.mass_events[0].overshoot, 0.58, 0.06));
    assert!(close(m.mass_events[0].max_abs_ez, 0.149, 0.06));
    assert!(close(m.mass_events[1].max_abs_ez, 0.251, 0.06));
}

#[test]
fn practical_preset_meets_the_claims_without_any_oracle() {
    let pm = s1(Preset::Practical);
    let abc = s1(Preset::Abc);
    for c in s1_claims("practical", &pm, &abc, true) {
        if c.gate {
            assert!(c.pass, "{} failed: {}", c.id, c.value);
        }
    }
    // spec §7 "Practical (prior 0.95)": 8/8 and M4 0.038.
    assert_eq!(pm.metrics.params_converged, 8);
    assert!(
        close(pm.metrics.param_error, 0.038, 0.10),
        "M4 {}",
        pm.metrics.param_error
    );
}

#[test]
fn levant_accelerations_meet_the_claims_in_place_of_the_oracle() {
    // Spec §6.3's second option: `corrected` with the DI accelerations from Levant's
    // differentiator of the measured rates (L = 1000 rad/s³, m/s³) instead of the plant's own;
    // every gated claim of spec §5 holds as with the oracle (measured: M3 7/8, t90 0.129 /
    // 0.102 s, M6 0.026 / 0.028 m, M7 0.037 rad settled in 0.19 s).
    let cfg = with_switches(with_preset(config("S1"), Preset::Corrected), |s| {
        s.accel = pmabc_core::control::settings::AccelSource::Levant { lipschitz: 1e3 };
    });
    let pm = outcome(&cfg);
    let abc = s1(Preset::Abc);
    for c in s1_claims("corrected+levant", &pm, &abc, true) {
        if c.gate {
            assert!(c.pass, "{} failed: {} (value {})", c.id, c.metric, c.value);
        }
    }
}

#[test]
fn literal_diverges() {
    let l = s1(Preset::Literal);
    assert!(
        !l.status.is_ok(),
        "Literal should diverge, got {}",
        l.status
    );
}

#[test]
fn halving_dt_changes_no_metric_by_more_than_five_percent() {
    let cfg = with_preset(config("S1"), Preset::Corrected);
    let mut fine = cfg.clone();
    fine.dt = cfg.dt / 2.0;
    let c = m11("corrected", &outcome(&cfg), &outcome(&fine));
    assert!(c.pass, "{}", c.value);
}

#[test]
fn the_printed_projection_condition_locks_the_norm_as_the_reference_implementation_found() {
    // spec §7: "Literal projection condition with `Corrected` otherwise: ‖β̂‖ locks onto the
    // sphere it first reaches. β̂_φ1 and β̂_θ1 end at β_M (1.5× truth); M3 5/8, M4 0.35."
    // (docs/errata.md N1: the rule acts at every β̂ ≠ 0, not only on the boundary.)
    let cfg = with_switches(with_preset(config("S1"), Preset::Corrected), |s| {
        s.projection = pmabc_core::control::settings::ProjectionMode::PaperLiteral
    });
    let o = outcome(&cfg);
    assert!(o.status.is_ok(), "{}", o.status);
    let m = &o.metrics;
    assert_eq!(m.params_converged, 5);
    assert!(close(m.param_error, 0.35, 0.06), "M4 {}", m.param_error);
    // β_M = 1.5‖β_φ‖ with β_φ = (I_x, 0, I_m) of Table 1 (spec §2.4: 0.01283).
    let p = pmabc_core::model::VehicleParams::table1();
    let b_m = 1.5 * (p.ix * p.ix + p.i_m * p.i_m).sqrt();
    for (i, name) in [(0, "β̂_φ1"), (3, "β̂_θ1")] {
        assert!(
            close(m.final_beta[i], b_m, 0.01),
            "{name} = {} against β_M = {b_m}",
            m.final_beta[i]
        );
    }
}

#[test]
fn horizontal_drift_of_direct_attitude_references_does_not_stop_a_long_run() {
    // spec §4.1: with direct attitude references "x and y drift"; S1 drifts ≈ 1.4 m/s, so a
    // fly-away test on the horizontal distance (100 m) would stop it near t = 65 s.
    let mut cfg = with_preset(config("S1"), Preset::Corrected);
    cfg.duration = 80.0;
    let o = outcome(&cfg);
    assert!(o.status.is_ok(), "{}", o.status);
    assert!(
        o.metrics.bounded.max_abs_ez < 0.05,
        "{}",
        o.metrics.bounded.max_abs_ez
    );
}

#[test]
fn a_shot_too_small_to_leave_the_tolerance_has_settled_at_once() {
    // spec §5 M7: settle = last time |e| > 1e-3 rad after the shot, minus t_r. A shot whose
    // error never exceeds 1e-3 rad is settled (0 s), not "never" (a milder shot must not score
    // worse than a stronger one).
    let mut cfg = with_preset(config("S1"), Preset::Corrected);
    cfg.duration = 2.5;
    cfg.disturbances.recoil[0].severity = 0.02;
    let ev = outcome(&cfg).metrics.recoil_events[0].clone();
    assert!(ev.peak_phi.max(ev.peak_theta) < 1e-3, "{ev:?}");
    assert_eq!(ev.settle, Some(0.0), "{ev:?}");
    // and a shot that does leave it still settles after a positive time.
    cfg.disturbances.recoil[0].severity = 0.05;
    let ev = outcome(&cfg).metrics.recoil_events[0].clone();
    assert!(ev.settle.is_some_and(|s| s > 0.0), "{ev:?}");
}
