//! Scenario S0 (spec §4.6): the Lyapunov sign check M10 and the integrator checks.
//!
//! S0 has no disturbance, no recoil, no payload, DI and projection off, so along exact
//! solutions every attitude channel's V of spec §2.2 satisfies V̇ = −c₁z_a² − c₂z_r² ≤ 0; a
//! per-sample increase above 1e-9·V(0) would be a sign erratum (or integration error).

mod common;
use common::*;
use pmabc_core::control::{ControlLaw, Pmabc, PmabcSettings};
use pmabc_sim::claims::m10;
use pmabc_sim::closed_loop::{join, ClosedLoop};
use pmabc_sim::config::{ControllerConfig, IntegratorConfig};
use pmabc_sim::integrate::{rk4_step, Dopri5};
use pmabc_sim::lyapunov::{altitude_check, attitude_check};

fn s0_settings() -> PmabcSettings {
    match config("S0").controller {
        ControllerConfig::Pmabc(s) => s,
        _ => panic!("S0 flies PMABC"),
    }
}

#[test]
fn lyapunov_functions_never_increase_under_s0() {
    let cfg = config("S0");
    let (st_att, att) = attitude_check(&cfg).unwrap();
    assert!(st_att.is_ok(), "{st_att}");
    let (st_alt, alt) = altitude_check(&cfg).unwrap();
    assert!(st_alt.is_ok(), "{st_alt}");
    let c = m10((&st_att, &att), (&st_alt, &alt));
    assert!(c.pass, "{}", c.value);
    // V decreases strictly in every channel (the reference implementation: attitude
    // −2.5e-12, altitude −4e-6): the largest per-sample change is negative.
    for i in 0..3 {
        assert!(att.max_rel_increase[i] < 0.0, "channel {i}: {att:?}");
    }
    assert!(alt.max_rel_increase[3] < 0.0, "{alt:?}");
}

fn rk4_to(
    cfg: &pmabc_sim::config::SimConfig,
    law: &Pmabc,
    dt: f64,
    t_end: f64,
) -> [f64; pmabc_sim::closed_loop::N_CL] {
    let mut sys = ClosedLoop::new(cfg, law);
    let mut x = join(&cfg.initial_state, &law.initial_state());
    for k in 0..(t_end / dt).round() as usize {
        x = rk4_step(&mut sys, k as f64 * dt, &x, dt);
    }
    x
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// RK4 over the whole closed loop (plant + controller states) converges to Dormand–Prince
/// with order 4 on S0, and agrees with it to 1e-8 once the step resolves the fastest mode.
///
/// The fastest mode is not the attitude loop (c₂/I ≈ 700 s⁻¹) but the β̂₃ adaptation through
/// the gyroscopic regressor Y₃ = ∓Ω_Φθ̇: with Table 1's b and k the initial yaw torque
/// U₄ ≈ 1.8 N·m gives Ω_Φ ≈ −1400 rad/s, and (z_r, β̂₃) oscillate at ω ≈ √(γ₃Y₃²/I) ≈ 7.7
/// krad/s. At the study's dt = 1e-4 (ωdt ≈ 0.8) RK4 is stable and fourth-order, but its error
/// on that transient is ~1e-3; at dt = 5e-6 it is below 1e-8.
#[test]
fn rk4_agrees_with_dormand_prince_on_s0() {
    let cfg = config("S0");
    let law = Pmabc::new(s0_settings()).unwrap();
    let t_end = 0.2;
    let x0 = join(&cfg.initial_state, &law.initial_state());
    let mut d = Dopri5::new(1e-12, 1e-14, 1e-6);
    let y = d
        .integrate(&mut ClosedLoop::new(&cfg, &law), 0.0, &x0, t_end)
        .unwrap();
    let e1 = max_diff(&rk4_to(&cfg, &law, 1e-4, t_end), &y);
    let e2 = max_diff(&rk4_to(&cfg, &law, 5e-5, t_end), &y);
    let ratio = e1 / e2;
    assert!(
        (ratio - 16.0).abs() < 3.0,
        "order check: {e1:e} / {e2:e} = {ratio}"
    );
    let e_fine = max_diff(&rk4_to(&cfg, &law, 5e-6, t_end), &y);
    assert!(e_fine < 1e-8, "max |RK4 − DP5| = {e_fine:e} at dt = 5e-6");
    // The runner's own Dopri5 mode completes S0.
    let mut dcfg = cfg.clone();
    dcfg.integrator = IntegratorConfig::Dopri5 {
        rtol: 1e-10,
        atol: 1e-12,
    };
    dcfg.duration = 0.5;
    assert!(outcome(&dcfg).status.is_ok());
}
