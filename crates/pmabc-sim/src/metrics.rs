//! The acceptance metrics of spec §5, computed while the run goes, at full step resolution
//! (spec §4.7: "compute peak metrics at full step resolution"). One source of truth for the
//! metric definitions: the integration tests, `pmabc run`'s summary, `reproduce` and sweeps all
//! use [`Metrics`].
//!
//! Windows scale with the run: M2 on [T − 2, T] (spec: [8, 10]), M4 on [1, T], M9 on
//! [T/2, T] (spec: [5, 10]); event windows follow the scenario's events.

use crate::runner::{Observer, RunResult, StepView};
use pmabc_core::model::idx;
use serde::Serialize;

/// Threshold of the recoil settle time \[rad\] (spec §5 M7).
pub const SETTLE_TOL: f64 = 1e-3;
/// Time after which M3 counts converged parameters \[s\] (spec §5 M3).
pub const M3_TIME: f64 = 0.1;

/// M1: bounded signals.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Bounded {
    /// max |φ| \[rad\].
    pub max_abs_phi: f64,
    /// max |θ| \[rad\].
    pub max_abs_theta: f64,
    /// max |z − z_d| \[m\].
    pub max_abs_ez: f64,
    /// min U₁ \[N\].
    pub min_u1: f64,
    /// max U₁ \[N\].
    pub max_u1: f64,
    /// max |U₂|, |U₃|, |U₄| (commanded) [N·m].
    pub max_abs_torque: [f64; 3],
}

/// One payload event (M5, M6).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MassEvent {
    /// Event time \[s\].
    pub t: f64,
    /// Payload before \[kg\].
    pub from: f64,
    /// Payload after \[kg\].
    pub to: f64,
    /// Time after the event at which the mass estimate first covers 90 % of the step \[s\];
    /// `None` if never. The estimate is the estimator state β̂_z2 (≈ m_p/Δ_z; m̂_p for the
    /// unified structure), the quantity of the paper's Fig. 4 and of the spec's §7 numbers.
    pub t90: Option<f64>,
    /// Overshoot of β̂_z2 beyond the new value until the next event, as a fraction of the step.
    pub overshoot: f64,
    /// max |z − z_d| on [t, t + 1] \[m\] (M6).
    pub max_abs_ez: f64,
}

/// One shot (M7).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RecoilEvent {
    /// Firing time \[s\].
    pub t: f64,
    /// Peak |e_φ| on [t, t + 0.5] \[rad\].
    pub peak_phi: f64,
    /// Peak |e_θ| on [t, t + 0.5] \[rad\].
    pub peak_theta: f64,
    /// Last time on [t, t + 1.6] with max(|e_φ|, |e_θ|) > 1e-3 rad, minus t \[s\]; 0 when the
    /// error never exceeds the tolerance after the shot; `None` ("never") when it still
    /// exceeds it at the end of the window or the run ends inside the window.
    pub settle: Option<f64>,
    /// max(|e_φ|, |e_θ|) at the end of the window \[rad\].
    pub residual: f64,
}

/// All per-run metrics of spec §5.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunMetrics {
    /// M1.
    pub bounded: Bounded,
    /// M2: RMS of e_φ, e_θ, e_ψ on [T − 2, T] \[rad\].
    pub rms_att: [f64; 3],
    /// M2 window \[s\].
    pub rms_window: [f64; 2],
    /// M3: number of the 8 attitude parameters within tolerance at t = 0.1 s.
    pub params_converged: u32,
    /// M3 per parameter (β_φ1..3, β_θ1..3, β_ψ1..2).
    pub params_converged_each: [bool; 8],
    /// M4: mean over parameters of the time-mean on [1, T] of |β̂ⱼ − βⱼ|/‖β‖.
    pub param_error: f64,
    /// M5/M6 per payload event.
    pub mass_events: Vec<MassEvent>,
    /// M7 per shot.
    pub recoil_events: Vec<RecoilEvent>,
    /// M8: max over time of f(β̂) for roll, pitch, yaw (≤ 0 means inside the set).
    pub max_f: [f64; 3],
    /// M8: max over time of the mass-interval violation.
    pub max_f_mass: f64,
    /// M9: RMS(ϱ̂_φ − ϱ_φ) on [T/2, T] [rad/s²].
    pub rho_rms: f64,
    /// M13: max |x − x_d|, |y − y_d| \[m\] (position scenarios only).
    pub max_abs_exy: Option<[f64; 2]>,
    /// Final estimates β̂ (8 attitude parameters) and m̂_p.
    pub final_beta: [f64; 8],
    /// Final m̂_p \[kg\].
    pub final_m_p: f64,
    /// Time reached \[s\].
    pub t_end: f64,
    /// Which windows and events the run reached (not serialised: [`RunMetrics::to_json`]
    /// writes what the run did not reach as `null`).
    #[serde(skip)]
    pub reached: Reached,
}

/// Which windows and events of the metrics a run covered: observed at least one step of and,
/// if the run stopped early, flown to the window's end (a window is cut at the run's duration).
///
/// A run that stops early (or is shorter than a window's start) leaves the window's value at
/// its initial 0, or at a value over part of the window, in [`RunMetrics`]; neither is the
/// metric. [`RunMetrics::to_json`] (`summary.json`) writes it as `null` and a sweep's
/// `runs.csv` as an empty cell, so a short or failed run never looks perfect.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reached {
    /// M2: [T − 2, T] flown.
    pub m2: bool,
    /// M3: the step at t = 0.1 s.
    pub m3: bool,
    /// M4: [1, T] flown.
    pub m4: bool,
    /// M9: [T/2, T] flown.
    pub m9: bool,
    /// M5/M6: each payload event's windows flown, to the next event and to t + 1 s (in
    /// [`RunMetrics::mass_events`] order).
    pub mass: Vec<bool>,
    /// M7: each shot's window [t, t + 1.6 s] flown (in [`RunMetrics::recoil_events`] order).
    pub recoil: Vec<bool>,
}

impl RunMetrics {
    /// The metrics as JSON (`summary.json`), with every value of a window or event the run did
    /// not reach as `null` ([`Reached`]); optional values (`t90`, `settle`, `max_abs_exy`) are
    /// `null` when absent, as serde writes them.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value;
        let mut v = serde_json::to_value(self).unwrap_or(Value::Null);
        let r = &self.reached;
        let blank = |v: &mut Value, keys: &[&str]| {
            if let Some(o) = v.as_object_mut() {
                for k in keys {
                    if let Some(x) = o.get_mut(*k) {
                        *x = Value::Null;
                    }
                }
            }
        };
        let windows: [(bool, &[&str]); 4] = [
            (r.m2, &["rms_att"]),
            (r.m3, &["params_converged", "params_converged_each"]),
            (r.m4, &["param_error"]),
            (r.m9, &["rho_rms"]),
        ];
        for (ok, keys) in windows {
            if !ok {
                blank(&mut v, keys);
            }
        }
        let events: [(&str, &[bool], &[&str]); 2] = [
            ("mass_events", &r.mass, &["overshoot", "max_abs_ez"]),
            (
                "recoil_events",
                &r.recoil,
                &["peak_phi", "peak_theta", "residual"],
            ),
        ];
        for (name, reached, keys) in events {
            if let Some(list) = v.get_mut(name).and_then(Value::as_array_mut) {
                for (e, ok) in list.iter_mut().zip(reached) {
                    if !ok {
                        blank(e, keys);
                    }
                }
            }
        }
        v
    }
}

/// Streaming computation of [`RunMetrics`].
#[derive(Clone, Debug)]
pub struct Metrics {
    m: RunMetrics,
    duration: f64,
    rms_acc: [f64; 3],
    rms_n: u64,
    err_acc: f64,
    err_n: u64,
    rho_acc: f64,
    rho_n: u64,
    m3_step: u64,
    mass_windows: Vec<(f64, f64)>,
    mass_ext: Vec<f64>,
    /// Half a step \[s\]: a completed run's last step is within dt/2 of its duration.
    tol: f64,
}

impl Metrics {
    /// Metrics for a run of the given configuration.
    pub fn new(cfg: &crate::config::SimConfig) -> Self {
        let d = &cfg.disturbances;
        let mut prev = d.payload_initial;
        let mut evs: Vec<_> = d.payload.clone();
        evs.sort_by(|a, b| a.t.total_cmp(&b.t));
        let mut mass_events = Vec::new();
        let mut mass_windows = Vec::new();
        for (i, e) in evs.iter().enumerate() {
            mass_events.push(MassEvent {
                t: e.t,
                from: prev,
                to: e.mass,
                ..Default::default()
            });
            let end = evs.get(i + 1).map_or(f64::INFINITY, |n| n.t);
            mass_windows.push((e.t, end));
            prev = e.mass;
        }
        let recoil_events = d
            .recoil
            .iter()
            .map(|r| RecoilEvent {
                t: r.t0,
                ..Default::default()
            })
            .collect();
        let n_mass = mass_events.len();
        Self {
            m: RunMetrics {
                bounded: Bounded {
                    min_u1: f64::INFINITY,
                    max_u1: f64::NEG_INFINITY,
                    ..Default::default()
                },
                rms_window: [(cfg.duration - 2.0).max(0.0), cfg.duration],
                mass_events,
                recoil_events,
                max_f: [f64::NEG_INFINITY; 3],
                max_f_mass: f64::NEG_INFINITY,
                max_abs_exy: cfg.references.has_position().then_some([0.0; 2]),
                reached: Reached {
                    mass: vec![false; n_mass],
                    recoil: vec![false; d.recoil.len()],
                    ..Default::default()
                },
                ..Default::default()
            },
            duration: cfg.duration,
            rms_acc: [0.0; 3],
            rms_n: 0,
            err_acc: 0.0,
            err_n: 0,
            rho_acc: 0.0,
            rho_n: 0,
            m3_step: (M3_TIME / cfg.dt).round() as u64,
            mass_windows,
            tol: 0.5 * cfg.dt + 1e-12,
            mass_ext: vec![f64::NAN; n_mass],
        }
    }

    /// The metrics so far (complete after the run).
    pub fn result(&self) -> &RunMetrics {
        &self.m
    }

    /// Take the metrics.
    pub fn into_result(self) -> RunMetrics {
        self.m
    }
}

/// |β̂ⱼ − βⱼ| ≤ 0.1·max(|βⱼ|, 0.1‖β‖) (spec §5; the floor handles the zero-valued β₂).
pub fn param_within_tolerance(hat: f64, truth: f64, norm: f64) -> bool {
    (hat - truth).abs() <= 0.1 * truth.abs().max(0.1 * norm)
}

fn flat8(e: &pmabc_core::control::Estimates) -> [f64; 8] {
    [
        e.beta_phi[0],
        e.beta_phi[1],
        e.beta_phi[2],
        e.beta_theta[0],
        e.beta_theta[1],
        e.beta_theta[2],
        e.beta_psi[0],
        e.beta_psi[1],
    ]
}

fn norms8(e: &pmabc_core::control::Estimates) -> [f64; 8] {
    let n = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (a, b, c) = (n(&e.beta_phi), n(&e.beta_theta), n(&e.beta_psi));
    [a, a, a, b, b, b, c, c]
}

impl Observer for Metrics {
    fn observe(&mut self, v: &StepView<'_>) {
        let x = v.x;
        let t = v.t;
        let cap = v.cap;
        let e_att = [
            x[idx::PHI] - cap.att_ref[0].r,
            x[idx::THETA] - cap.att_ref[1].r,
            x[idx::PSI] - cap.att_ref[2].r,
        ];
        let ez = x[idx::Z] - cap.reference.z.r;
        let m = &mut self.m;
        let b = &mut m.bounded;
        b.max_abs_phi = b.max_abs_phi.max(x[idx::PHI].abs());
        b.max_abs_theta = b.max_abs_theta.max(x[idx::THETA].abs());
        b.max_abs_ez = b.max_abs_ez.max(ez.abs());
        b.min_u1 = b.min_u1.min(cap.cmd.u[0]);
        b.max_u1 = b.max_u1.max(cap.cmd.u[0]);
        for i in 0..3 {
            b.max_abs_torque[i] = b.max_abs_torque[i].max(cap.cmd.u[i + 1].abs());
        }
        if t >= m.rms_window[0] - 1e-12 {
            for i in 0..3 {
                self.rms_acc[i] += e_att[i] * e_att[i];
            }
            self.rms_n += 1;
        }
        let hat = flat8(v.est);
        let tru = flat8(v.truth);
        let nrm = norms8(v.truth);
        if v.k == self.m3_step {
            m.reached.m3 = true;
            let mut n = 0;
            for j in 0..8 {
                let ok = param_within_tolerance(hat[j], tru[j], nrm[j]);
                m.params_converged_each[j] = ok;
                n += ok as u32;
            }
            m.params_converged = n;
        }
        if t >= 1.0 - 1e-12 {
            let mut s = 0.0;
            for j in 0..8 {
                s += (hat[j] - tru[j]).abs() / nrm[j];
            }
            self.err_acc += s / 8.0;
            self.err_n += 1;
        }
        for i in 0..3 {
            m.max_f[i] = m.max_f[i].max(v.est.f[i]);
        }
        m.max_f_mass = m.max_f_mass.max(v.est.f_mass);
        if t >= 0.5 * self.duration - 1e-12 {
            let d = v.est.rho[0] - cap.ext.rho[0];
            self.rho_acc += d * d;
            self.rho_n += 1;
        }
        for (i, ev) in m.mass_events.iter_mut().enumerate() {
            let (t0, t_next) = self.mass_windows[i];
            if t + 1e-12 < t0 {
                continue;
            }
            m.reached.mass[i] = true;
            let step = ev.to - ev.from;
            if t < t_next {
                let m_hat = v.est.beta_z2;
                let frac = if step != 0.0 {
                    (m_hat - ev.from) / step
                } else {
                    1.0
                };
                if ev.t90.is_none() && frac >= 0.9 {
                    ev.t90 = Some(t - t0);
                }
                let ext = &mut self.mass_ext[i];
                *ext = if ext.is_nan() {
                    m_hat
                } else if step >= 0.0 {
                    ext.max(m_hat)
                } else {
                    ext.min(m_hat)
                };
                if step != 0.0 {
                    ev.overshoot = ((*ext - ev.to) / step).max(0.0);
                }
            }
            if t <= t0 + 1.0 + 1e-12 {
                ev.max_abs_ez = ev.max_abs_ez.max(ez.abs());
            }
        }
        for (i, ev) in m.recoil_events.iter_mut().enumerate() {
            let tau = t - ev.t;
            if tau < -1e-12 {
                continue;
            }
            m.reached.recoil[i] = true;
            if tau <= 0.5 + 1e-12 {
                ev.peak_phi = ev.peak_phi.max(e_att[0].abs());
                ev.peak_theta = ev.peak_theta.max(e_att[1].abs());
            }
            if tau <= 1.6 + 1e-12 {
                let e = e_att[0].abs().max(e_att[1].abs());
                ev.residual = e;
                if e > SETTLE_TOL {
                    ev.settle = Some(tau.max(0.0));
                } else if ev.settle.is_none() {
                    // Within tolerance from the shot on (so far): settled at once. "Never"
                    // would score a shot too small to disturb the vehicle as a failure.
                    ev.settle = Some(0.0);
                }
            }
        }
        if let (Some(exy), Some([rx, ry])) = (m.max_abs_exy.as_mut(), cap.reference.xy) {
            exy[0] = exy[0].max((x[idx::X] - rx.r).abs());
            exy[1] = exy[1].max((x[idx::Y] - ry.r).abs());
        }
        m.final_beta = hat;
        m.final_m_p = v.est.m_p;
        m.t_end = t;
    }

    fn finish(&mut self, result: &RunResult) {
        // A window counts only when the run flew all of it (up to the run's duration): a run
        // that stopped inside a window has a partial value, which is not the metric (an RMS
        // or a peak over part of the window can look better than the whole).
        let (t_end, duration, tol) = (self.m.t_end, self.duration, self.tol);
        let done = move |end: f64| t_end >= end.min(duration) - tol;
        let m = &mut self.m;
        m.reached.m2 = self.rms_n > 0 && done(duration);
        m.reached.m4 = self.err_n > 0 && done(duration);
        m.reached.m9 = self.rho_n > 0 && done(duration);
        for (i, &(t0, t_next)) in self.mass_windows.iter().enumerate() {
            // The overshoot runs to the next event, the M6 peak over [t0, t0 + 1].
            m.reached.mass[i] &= done(t_next.max(t0 + 1.0));
        }
        for (i, ev) in m.recoil_events.iter().enumerate() {
            m.reached.recoil[i] &= done(ev.t + 1.6);
        }
        if self.rms_n > 0 {
            for i in 0..3 {
                m.rms_att[i] = (self.rms_acc[i] / self.rms_n as f64).sqrt();
            }
        }
        if self.err_n > 0 {
            m.param_error = self.err_acc / self.err_n as f64;
        }
        if self.rho_n > 0 {
            m.rho_rms = (self.rho_acc / self.rho_n as f64).sqrt();
        }
        for ev in m.recoil_events.iter_mut() {
            // Still above tolerance at the end of the window (or the run ended inside it):
            // the error never resettled.
            if ev.residual > SETTLE_TOL || result.t_end < ev.t + 1.6 - 1e-9 {
                ev.settle = None;
            }
        }
    }
}
