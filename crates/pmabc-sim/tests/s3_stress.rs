//! Scenario S3 (spec §4.6): rotor-limited actuators, recoil severity s_r ∈ {0, 0.1, 1};
//! claim M12 and the spec §7 findings.

mod common;
use common::*;
use pmabc_core::control::Preset;
use pmabc_sim::claims::{bounded, m12};

fn s3(p: Preset, severity: f64) -> pmabc_sim::claims::Outcome {
    let mut cfg = with_preset(config("S3"), p);
    for r in &mut cfg.disturbances.recoil {
        r.severity = severity;
    }
    outcome(&cfg)
}

#[test]
fn pmabc_stays_bounded_under_saturation_and_abc_does_not() {
    let runs: Vec<_> = [0.0, 0.1]
        .iter()
        .map(|&s| (s, s3(Preset::Corrected, s), s3(Preset::Abc, s)))
        .collect();
    let c = m12("corrected", &runs);
    assert!(c.pass, "{}", c.value);
    for (s, pm, abc) in &runs {
        // spec §7: at s_r = 0 and 0.1 Corrected passes M1, M2, M5, M6; ABC diverges.
        assert!(
            pm.metrics.mass_events.iter().all(|e| e.max_abs_ez <= 0.05),
            "s_r={s}"
        );
        assert!(
            !bounded(abc),
            "ABC should diverge under rotor limits at s_r={s}: {}",
            abc.status
        );
    }
    // s_r = 0.1: peak attitude error 0.004 rad in the reference implementation.
    let peak = runs[1].1.metrics.recoil_events[0].peak_phi;
    assert!(close(peak, 0.004, 0.15), "{peak}");
}

#[test]
fn full_severity_recoil_cannot_be_rejected_with_real_rotors() {
    // spec §4.3: rejecting the recoil needs ~30 N·m against 2.76 N·m available; the reference
    // implementation saw a 0.5 rad excursion and lost altitude.
    let o = s3(Preset::Corrected, 1.0);
    assert!(!bounded(&o), "{}", o.status);
    assert!(o.metrics.recoil_events[0].peak_phi > 0.3);
}
