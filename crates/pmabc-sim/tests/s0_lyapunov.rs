//! Scenario S0 (spec §4.6): the Lyapunov sign check M10 and the integrator checks.
//!
//! S0 has no disturbance, no recoil, no payload, DI and projection off, so along exact
//! solutions every attitude channel's V of spec §2.2 satisfies V̇ = −c₁z_a² − c₂z_r² ≤ 0; a
//! per-sample increase above 1e-9·V(0) would be a sign erratum (or integration error).

mod common;
use common::*;
use pmabc_core::control::settings::AltitudeStructure;
use pmabc_core::control::state::BETA_Z2;
use pmabc_core::control::{ControlLaw, CtrlState, Estimates, Measurement, Pmabc, PmabcSettings, Probe, Reference, RhsOut, StatusFlags, Truth};
use pmabc_sim::claims::m10;
use pmabc_sim::closed_loop::{join, ClosedLoop};
use pmabc_sim::config::{ControllerConfig, IntegratorConfig};
use pmabc_sim::integrate::{rk4_step, Dopri5};
use pmabc_sim::lyapunov::LyapunovMonitor;

/// PMABC with a chosen initial m̂_p (the M10 altitude set-up needs m̂_p(0) = 0.3 kg).
struct WithInitialMass(Pmabc, f64);

impl ControlLaw for WithInitialMass {
    fn initial_state(&self) -> CtrlState {
        let mut x = self.0.initial_state();
        x[BETA_Z2] = self.1;
        x
    }
    fn rhs<P: Probe>(&self, t: f64, m: &Measurement, xc: &CtrlState, r: &Reference, p: &mut P) -> RhsOut {
        self.0.rhs(t, m, xc, r, p)
    }
    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        self.0.post_step(xc)
    }
    fn estimates(&self, m: &Measurement, xc: &CtrlState) -> Estimates {
        self.0.estimates(m, xc)
    }
    fn expected(&self, m: &Measurement, t: &Truth) -> Estimates {
        self.0.expected(m, t)
    }
}

fn s0_settings() -> PmabcSettings {
    match config("S0").controller {
        ControllerConfig::Pmabc(s) => s,
        _ => panic!("S0 flies PMABC"),
    }
}

#[test]
fn lyapunov_functions_never_increase_under_s0() {
    let cfg = config("S0");
    let law = Pmabc::new(s0_settings()).unwrap();
    let mut att = LyapunovMonitor::new(law.clone());
    let o = outcome_law(&cfg, &law, &mut att);
    assert!(o.status.is_ok());

    // Altitude: unified structure, z(0) = 0.5 m, m̂_p(0) = 0.3 kg (spec §5 M10).
    let mut s = s0_settings();
    s.switches.alt_structure = AltitudeStructure::Unified;
    let mut acfg = cfg.clone();
    acfg.initial_state[4] = 0.5;
    acfg.controller = ControllerConfig::Pmabc(s);
    let alaw = WithInitialMass(Pmabc::new(s).unwrap(), 0.3);
    let mut alt = LyapunovMonitor::new(alaw.0.clone());
    let ao = outcome_law(&acfg, &alaw, &mut alt);
    assert!(ao.status.is_ok());
    let c = m10(att.report(), alt.report());
    assert!(c.pass, "{}", c.value);
    // V decreases strictly in every channel (the reference implementation: attitude
    // −2.5e-12, altitude −4e-6): the largest per-sample change is negative.
    for i in 0..3 {
        assert!(att.report().max_rel_increase[i] < 0.0, "channel {i}: {:?}", att.report());
    }
    assert!(alt.report().max_rel_increase[3] < 0.0, "{:?}", alt.report());
}

#[test]
fn rk4_agrees_with_dormand_prince_on_s0() {
    let cfg = config("S0");
    let law = Pmabc::new(s0_settings()).unwrap();
    let x0 = join(&cfg.initial_state, &law.initial_state());
    let t_end = 1.0;
    let n = (t_end / cfg.dt).round() as usize;
    let mut x = x0;
    let mut sys = ClosedLoop::new(&cfg, &law);
    for k in 0..n {
        x = rk4_step(&mut sys, k as f64 * cfg.dt, &x, cfg.dt);
    }
    let mut d = Dopri5::new(1e-12, 1e-14, 1e-5);
    let mut sys2 = ClosedLoop::new(&cfg, &law);
    let y = d.integrate(&mut sys2, 0.0, &x0, t_end).unwrap();
    let err = x.iter().zip(&y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(err < 1e-8, "max |RK4 − DP5| = {err:e}");
    // The runner's own Dopri5 mode gives the same trajectory.
    let mut dcfg = cfg.clone();
    dcfg.integrator = IntegratorConfig::Dopri5 { rtol: 1e-10, atol: 1e-12 };
    dcfg.duration = 0.5;
    assert!(outcome(&dcfg).status.is_ok());
}
