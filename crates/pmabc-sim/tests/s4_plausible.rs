//! Scenario S4 (spec §4.6): Table 1 with the plausible thrust coefficient k = 1.4865e-5 and
//! Ω_max = 908 rad/s; the conclusions of S1 must not change (spec §7).

mod common;
use common::*;
use pmabc_core::control::Preset;
use pmabc_sim::claims::{bounded, s1_claims};

#[test]
fn same_conclusions_with_plausible_k() {
    let pm = outcome(&with_preset(config("S4"), Preset::Corrected));
    let abc = outcome(&with_preset(config("S4"), Preset::Abc));
    for c in s1_claims("corrected", &pm, &abc, true) {
        if c.gate {
            assert!(c.pass, "{}: {}", c.id, c.value);
        }
    }
    // spec §7: Corrected M3 7/8, M4 0.07; ABC bounded but bursting (M4 7.8).
    assert!(pm.metrics.params_converged >= 7);
    assert!(
        close(pm.metrics.param_error, 0.07, 0.10),
        "{}",
        pm.metrics.param_error
    );
    assert!(bounded(&abc), "{}", abc.status);
    assert!(
        close(abc.metrics.param_error, 7.8, 0.06),
        "{}",
        abc.metrics.param_error
    );
}
