//! Lyapunov monitors for spec §5 M10: the per-sample increase of each attitude channel's V
//! (spec §2.2) and of the altitude V of the `Unified` structure, relative to V(0).
//!
//! Under S0 (no disturbance, no recoil, no payload, DI and projection off) the analytic
//! derivative is V̇ = −c₁z_a² − c₂z_r² ≤ 0, so V must never increase beyond integration error.

use crate::config::{ControllerConfig, SimConfig};
use crate::runner::{run_law, run_law_with, ExitStatus, Limits, Observer, StepView};
use pmabc_core::control::channel::errors;
use pmabc_core::control::settings::{AltitudeStructure, SettingsError};
use pmabc_core::control::state::BETA_Z2;
use pmabc_core::control::{
    ControlLaw, CtrlState, Estimates, Measurement, Pmabc, Probe, Reference, RhsOut, StatusFlags,
    Truth,
};
use pmabc_core::model::idx;
use serde::Serialize;

/// Result of a Lyapunov monitor.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LyapunovReport {
    /// V(0) per channel: roll, pitch, yaw, altitude.
    pub v0: [f64; 4],
    /// max over samples of (V_{k+1} − V_k)/V(0) per channel (negative: strictly decreasing).
    pub max_rel_increase: [f64; 4],
    /// Whether the altitude V was monitored (only for the `Unified` structure).
    pub altitude_monitored: bool,
}

/// Observer computing the channels' Lyapunov functions at every step.
pub struct LyapunovMonitor {
    law: Pmabc,
    last: Option<[f64; 4]>,
    report: LyapunovReport,
}

impl LyapunovMonitor {
    /// Monitor a PMABC law.
    pub fn new(law: Pmabc) -> Self {
        let unified = law.settings().switches.alt_structure == AltitudeStructure::Unified;
        Self {
            law,
            last: None,
            report: LyapunovReport {
                max_rel_increase: [f64::NEG_INFINITY; 4],
                altitude_monitored: unified,
                ..Default::default()
            },
        }
    }

    /// The report.
    pub fn report(&self) -> &LyapunovReport {
        &self.report
    }

    fn values(&self, v: &StepView<'_>) -> [f64; 4] {
        let x = v.x;
        let (e, tr) = (v.est, v.truth);
        let rho = v.cap.ext.rho;
        let q = self.law.roll().q;
        let chi = |d: f64| if q != 0.0 { d / q } else { 0.0 };
        let r = v.cap.att_ref;
        let roll = self.law.roll();
        let er = errors(roll.gains.c1, x[idx::PHI], x[idx::DPHI], &r[0]);
        let vr = roll.lyapunov(
            &er,
            &tr.beta_phi,
            &e.beta_phi,
            rho[0] - e.rho[0],
            chi(v.cap.ext.recoil[0]) - e.chi[0],
        );
        let pitch = self.law.pitch();
        let ep = errors(pitch.gains.c1, x[idx::THETA], x[idx::DTHETA], &r[1]);
        let vp = pitch.lyapunov(
            &ep,
            &tr.beta_theta,
            &e.beta_theta,
            rho[1] - e.rho[1],
            chi(v.cap.ext.recoil[1]) - e.chi[1],
        );
        let yaw = self.law.yaw();
        let ey = errors(yaw.gains.c1, x[idx::PSI], x[idx::DPSI], &r[2]);
        let vy = yaw.lyapunov(&ey, &tr.beta_psi, &e.beta_psi, rho[2] - e.rho[2], 0.0);
        let va = if self.report.altitude_monitored {
            let a = self.law.altitude();
            let ez = errors(a.gains.c_z1, x[idx::Z], x[idx::VZ], &v.cap.reference.z);
            let m = v.cfg.vehicle.m_o + v.m_p;
            let mt = v.m_p - e.beta_z2;
            let g = a.gains.gamma_z1;
            0.5 * ez.z_a * ez.z_a
                + 0.5 * m * ez.z_r * ez.z_r
                + if g > 0.0 { mt * mt / (2.0 * g) } else { 0.0 }
        } else {
            0.0
        };
        [vr, vp, vy, va]
    }
}

impl Observer for LyapunovMonitor {
    fn observe(&mut self, v: &StepView<'_>) {
        let now = self.values(v);
        match self.last {
            None => self.report.v0 = now,
            Some(prev) => {
                for i in 0..4 {
                    if self.report.v0[i] > 0.0 {
                        let inc = (now[i] - prev[i]) / self.report.v0[i];
                        self.report.max_rel_increase[i] = self.report.max_rel_increase[i].max(inc);
                    }
                }
            }
        }
        self.last = Some(now);
    }
}

/// A law with a chosen initial mass estimate (the M10 altitude set-up: m̂_p(0) = 0.3 kg).
pub struct WithInitialMass(pub Pmabc, pub f64);

impl ControlLaw for WithInitialMass {
    fn initial_state(&self) -> CtrlState {
        let mut x = self.0.initial_state();
        x[BETA_Z2] = self.1;
        x
    }
    fn rhs<P: Probe>(
        &self,
        t: f64,
        m: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        p: &mut P,
    ) -> RhsOut {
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

fn pmabc_settings(cfg: &SimConfig) -> Result<pmabc_core::control::PmabcSettings, SettingsError> {
    match cfg.controller {
        ControllerConfig::Pmabc(s) => Ok(s),
        _ => Err(SettingsError {
            field: "controller",
            value: f64::NAN,
            allowed: "the Lyapunov checks need a PMABC controller",
        }),
    }
}

/// M10, attitude: run a (S0) configuration and monitor the three attitude channels' V.
pub fn attitude_check(cfg: &SimConfig) -> Result<(ExitStatus, LyapunovReport), SettingsError> {
    let law = Pmabc::new(pmabc_settings(cfg)?)?;
    let mut mon = LyapunovMonitor::new(law.clone());
    let r = run_law(cfg, &law, &mut [&mut mon]);
    Ok((r.status, mon.report))
}

/// M10, altitude (spec §5): the same configuration (no stop on U₁ ≤ 0) with the `Unified` altitude structure,
/// z(0) = 0.5 m and m̂_p(0) = 0.3 kg, monitoring V = ½z₇² + (m/2)z₈² + m̃_p²/(2γ_z1).
pub fn altitude_check(cfg: &SimConfig) -> Result<(ExitStatus, LyapunovReport), SettingsError> {
    let mut s = pmabc_settings(cfg)?;
    s.switches.alt_structure = AltitudeStructure::Unified;
    let mut acfg = cfg.clone();
    acfg.initial_state[pmabc_core::model::idx::Z] = 0.5;
    acfg.controller = ControllerConfig::Pmabc(s);
    let law = WithInitialMass(Pmabc::new(s)?, 0.3);
    let mut mon = LyapunovMonitor::new(law.0.clone());
    // Starting 0.5 m above a reference that starts at 0, the law commands U₁ < 0 for a few
    // milliseconds; the check is of the mathematics (ideal actuators), so that is allowed.
    let r = run_law_with(
        &acfg,
        &law,
        &mut [&mut mon],
        &Limits {
            positive_thrust: false,
            ..acfg.limits
        },
    );
    Ok((r.status, mon.report))
}
