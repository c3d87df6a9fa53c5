//! The runner: owns time, events, the integration loop, health checks and observers.
//!
//! Time is always t_k = k·dt from the integer step index k (spec §4.4), never an accumulated
//! sum. At every step the closed loop is evaluated at (t_k, X_k); that evaluation is both what
//! observers see (metrics are computed at full step resolution, spec §4.7) and RK4's first
//! stage. After each accepted step the controller's post-step hook runs (discrete
//! re-projection, spec §2.4) and the new state is checked (spec §2.10 step 11).

use crate::closed_loop::{join, split, Capture, ClState, ClosedLoop, N_CL};
use crate::config::{ControllerConfig, IntegratorConfig, SimConfig};
use crate::disturbance::PayloadSchedule;
use crate::integrate::{rk4_step_with_k1, Dopri5};
use pmabc_core::control::settings::SettingsError;
use pmabc_core::control::{
    Backstepping, ControlLaw, CtrlState, Estimates, Measurement, Pmabc, Probe, Reference, RhsOut,
    StatusFlags, Truth,
};
use pmabc_core::model::{idx, PlantState, NX};

/// Attitude beyond which the run stops [rad]: Remark 2 requires |φ|, |θ| < π/2; the Euler-rate
/// model and Δ_z = C_θC_φ lose meaning well before, so 1.5 rad (86°) is where the spec stops.
pub const ATTITUDE_LIMIT: f64 = 1.5;
/// Body-rate magnitude beyond which the run stops [rad/s] (RotorPy's over-spin limit).
pub const RATE_LIMIT: f64 = 100.0;
/// Tracking error beyond which the run counts as a fly-away [m].
pub const FLY_AWAY: f64 = 100.0;

/// Names of the plant states, for messages and CSV headers.
pub const STATE_NAMES: [&str; NX] = [
    "x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi",
];

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum ExitStatus {
    /// Completed the whole duration.
    Ok,
    /// A state became non-finite.
    NonFinite {
        /// Offending variable.
        var: String,
        /// Time [s].
        t: f64,
    },
    /// |φ| or |θ| reached [`ATTITUDE_LIMIT`] (Remark 2).
    AttitudeLimit {
        /// `phi` or `theta`.
        var: &'static str,
        /// Value [rad].
        value: f64,
        /// Time [s].
        t: f64,
    },
    /// The commanded thrust U₁ was ≤ 0 (Remark 1).
    ThrustNonPositive {
        /// U₁ [N].
        u1: f64,
        /// Time [s].
        t: f64,
    },
    /// A body rate exceeded [`RATE_LIMIT`].
    OverSpin {
        /// `dphi`, `dtheta` or `dpsi`.
        var: &'static str,
        /// Value [rad/s].
        value: f64,
        /// Time [s].
        t: f64,
    },
    /// The tracking error exceeded [`FLY_AWAY`].
    FlyAway {
        /// Distance [m].
        distance: f64,
        /// Time [s].
        t: f64,
    },
    /// The adaptive integrator could not proceed.
    IntegratorFailure {
        /// Time [s].
        t: f64,
    },
}

impl ExitStatus {
    /// True for a completed run.
    pub fn is_ok(&self) -> bool {
        matches!(self, ExitStatus::Ok)
    }

    /// Short machine-readable kind: `ok`, `diverged`, `attitude_limit`, `thrust_nonpositive`,
    /// `over_spin`, `fly_away`, `integrator_failure`.
    pub fn kind(&self) -> &'static str {
        match self {
            ExitStatus::Ok => "ok",
            ExitStatus::NonFinite { .. } => "diverged",
            ExitStatus::AttitudeLimit { .. } => "attitude_limit",
            ExitStatus::ThrustNonPositive { .. } => "thrust_nonpositive",
            ExitStatus::OverSpin { .. } => "over_spin",
            ExitStatus::FlyAway { .. } => "fly_away",
            ExitStatus::IntegratorFailure { .. } => "integrator_failure",
        }
    }

    /// Time at which the run stopped, if it did not complete [s].
    pub fn time(&self) -> Option<f64> {
        match *self {
            ExitStatus::Ok => None,
            ExitStatus::NonFinite { t, .. }
            | ExitStatus::AttitudeLimit { t, .. }
            | ExitStatus::ThrustNonPositive { t, .. }
            | ExitStatus::OverSpin { t, .. }
            | ExitStatus::FlyAway { t, .. }
            | ExitStatus::IntegratorFailure { t } => Some(t),
        }
    }
}

impl std::fmt::Display for ExitStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExitStatus::Ok => write!(f, "ok"),
            ExitStatus::NonFinite { var, t } => {
                write!(f, "diverged: non-finite {var} at t={t:.4} s")
            }
            ExitStatus::AttitudeLimit { var, value, t } => {
                write!(
                    f,
                    "attitude_limit: |{var}| = {:.4} rad >= {ATTITUDE_LIMIT} rad at t={t:.4} s",
                    value.abs()
                )
            }
            ExitStatus::ThrustNonPositive { u1, t } => write!(
                f,
                "thrust_nonpositive: U1 = {u1:.4} N <= 0 at t={t:.4} s (Remark 1)"
            ),
            ExitStatus::OverSpin { var, value, t } => write!(
                f,
                "over_spin: |{var}| = {:.3} rad/s > {RATE_LIMIT} rad/s at t={t:.4} s",
                value.abs()
            ),
            ExitStatus::FlyAway { distance, t } => write!(
                f,
                "fly_away: tracking error {distance:.2} m > {FLY_AWAY} m at t={t:.4} s"
            ),
            ExitStatus::IntegratorFailure { t } => {
                write!(f, "integrator_failure: step size underflow at t={t:.4} s")
            }
        }
    }
}

/// What a run returns.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// Why it ended.
    pub status: ExitStatus,
    /// Steps taken.
    pub steps: u64,
    /// Last time reached [s].
    pub t_end: f64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Union of every controller flag raised during the run.
    pub flags: StatusFlags,
}

/// One observed instant: the state at t_k and the closed-loop evaluation there.
pub struct StepView<'a> {
    /// Step index k.
    pub k: u64,
    /// t_k = k·dt [s].
    pub t: f64,
    /// Plant state.
    pub x: &'a PlantState,
    /// Controller state.
    pub xc: &'a CtrlState,
    /// The evaluation at (t_k, X_k).
    pub cap: &'a Capture,
    /// Estimates in the law's parameterisation.
    pub est: &'a Estimates,
    /// Their true values.
    pub truth: &'a Estimates,
    /// Payload mass during the step [kg].
    pub m_p: f64,
    /// The run's configuration.
    pub cfg: &'a SimConfig,
}

/// Something that watches a run step by step (metrics, logs).
pub trait Observer {
    /// Called at every step k = 0, 1, …, N (and at the failing step of a stopped run).
    fn observe(&mut self, v: &StepView<'_>);
    /// Called once at the end.
    fn finish(&mut self, _result: &RunResult) {}
}

/// A law chosen at run time.
// Matched on every right-hand-side call: keeping the law inline avoids a pointer chase.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyLaw {
    /// PMABC (any preset).
    Pmabc(Pmabc),
    /// Non-adaptive backstepping.
    Backstepping(Backstepping),
}

impl AnyLaw {
    /// Build the law a configuration asks for.
    pub fn build(cfg: &SimConfig) -> Result<Self, SettingsError> {
        Ok(match &cfg.controller {
            ControllerConfig::Pmabc(s) => AnyLaw::Pmabc(Pmabc::new(*s)?),
            ControllerConfig::Backstepping(s) => AnyLaw::Backstepping(Backstepping::new(*s)?),
        })
    }
}

impl ControlLaw for AnyLaw {
    fn initial_state(&self) -> CtrlState {
        match self {
            AnyLaw::Pmabc(l) => l.initial_state(),
            AnyLaw::Backstepping(l) => l.initial_state(),
        }
    }
    fn rhs<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        match self {
            AnyLaw::Pmabc(l) => l.rhs(t, meas, xc, r, probe),
            AnyLaw::Backstepping(l) => l.rhs(t, meas, xc, r, probe),
        }
    }
    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        match self {
            AnyLaw::Pmabc(l) => l.post_step(xc),
            AnyLaw::Backstepping(l) => l.post_step(xc),
        }
    }
    fn estimates(&self, meas: &Measurement, xc: &CtrlState) -> Estimates {
        match self {
            AnyLaw::Pmabc(l) => l.estimates(meas, xc),
            AnyLaw::Backstepping(l) => l.estimates(meas, xc),
        }
    }
    fn expected(&self, meas: &Measurement, truth: &Truth) -> Estimates {
        match self {
            AnyLaw::Pmabc(l) => l.expected(meas, truth),
            AnyLaw::Backstepping(l) => l.expected(meas, truth),
        }
    }
}

/// Run a configuration with its own law.
pub fn run(
    cfg: &SimConfig,
    observers: &mut [&mut dyn Observer],
) -> Result<RunResult, SettingsError> {
    Ok(match AnyLaw::build(cfg)? {
        AnyLaw::Pmabc(l) => run_law(cfg, &l, observers),
        AnyLaw::Backstepping(l) => run_law(cfg, &l, observers),
    })
}

/// Number of steps N = round(duration/dt).
pub fn step_count(cfg: &SimConfig) -> u64 {
    (cfg.duration / cfg.dt).round() as u64
}

fn check_state(x: &ClState, t: f64, reference: &Reference, x0: &PlantState) -> Option<ExitStatus> {
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        let var = if i < NX {
            STATE_NAMES[i].to_string()
        } else {
            format!("controller state {}", i - NX)
        };
        return Some(ExitStatus::NonFinite { var, t });
    }
    for (var, i) in [("phi", idx::PHI), ("theta", idx::THETA)] {
        if x[i].abs() >= ATTITUDE_LIMIT {
            return Some(ExitStatus::AttitudeLimit {
                var,
                value: x[i],
                t,
            });
        }
    }
    for (var, i) in [
        ("dphi", idx::DPHI),
        ("dtheta", idx::DTHETA),
        ("dpsi", idx::DPSI),
    ] {
        if x[i].abs() > RATE_LIMIT {
            return Some(ExitStatus::OverSpin {
                var,
                value: x[i],
                t,
            });
        }
    }
    // Horizontal error against the position reference, or against the start when the
    // attitude is commanded directly (then x, y drift by design, spec §4.1).
    let (xr, yr) = match reference.xy {
        Some([rx, ry]) => (rx.r, ry.r),
        None => (x0[idx::X], x0[idx::Y]),
    };
    let ez = x[idx::Z] - reference.z.r;
    let d = ((x[idx::X] - xr).powi(2) + (x[idx::Y] - yr).powi(2) + ez * ez).sqrt();
    if d > FLY_AWAY {
        return Some(ExitStatus::FlyAway { distance: d, t });
    }
    None
}

/// Which health checks stop a run (spec §2.10 step 11; issue 7 makes them scenario fields).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Stop when the commanded U₁ ≤ 0 (Remark 1). Off only for pure mathematical checks with
    /// ideal actuators (the M10 altitude set-up commands U₁ < 0 for a few ms).
    pub positive_thrust: bool,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            positive_thrust: true,
        }
    }
}

/// Run a configuration with a given law (generic, so benchmarks and tests avoid dispatch).
pub fn run_law<C: ControlLaw>(
    cfg: &SimConfig,
    law: &C,
    observers: &mut [&mut dyn Observer],
) -> RunResult {
    run_law_with(cfg, law, observers, &Limits::default())
}

/// [`run_law`] with explicit health-check limits.
pub fn run_law_with<C: ControlLaw>(
    cfg: &SimConfig,
    law: &C,
    observers: &mut [&mut dyn Observer],
    limits: &Limits,
) -> RunResult {
    let start = std::time::Instant::now();
    let n = step_count(cfg);
    let dt = cfg.dt;
    let schedule = PayloadSchedule::new(
        cfg.disturbances.payload_initial,
        &cfg.disturbances.payload,
        dt,
    );
    let mut cl = ClosedLoop::new(cfg, law);
    let mut x = join(&cfg.initial_state, &law.initial_state());
    let mut dopri = match cfg.integrator {
        IntegratorConfig::Dopri5 { rtol, atol } => Some(Dopri5::new(rtol, atol, dt)),
        IntegratorConfig::Rk4 => None,
    };
    let mut flags = StatusFlags::NONE;
    let mut status = ExitStatus::Ok;
    let mut k = 0u64;
    let observe = |observers: &mut [&mut dyn Observer],
                   k: u64,
                   t: f64,
                   x: &ClState,
                   cap: &Capture,
                   m_p: f64| {
        if observers.is_empty() {
            return;
        }
        let (p, c) = split(x);
        let meas = Measurement { x: p };
        let est = law.estimates(&meas, &c);
        let truth = law.expected(&meas, &Truth::from_vehicle(&cfg.vehicle, m_p));
        let v = StepView {
            k,
            t,
            x: &p,
            xc: &c,
            cap,
            est: &est,
            truth: &truth,
            m_p,
            cfg,
        };
        for o in observers.iter_mut() {
            o.observe(&v);
        }
    };
    loop {
        let t = k as f64 * dt;
        cl.m_p = schedule.mass_at_step(k);
        let (k1, cap) = cl.eval(t, &x);
        flags |= cap.flags;
        observe(observers, k, t, &x, &cap, cl.m_p);
        if limits.positive_thrust && cap.cmd.u[0].is_finite() && cap.cmd.u[0] <= 0.0 {
            status = ExitStatus::ThrustNonPositive {
                u1: cap.cmd.u[0],
                t,
            };
            break;
        }
        if k == n {
            break;
        }
        let t1 = (k + 1) as f64 * dt;
        let mut next = match dopri.as_mut() {
            None => rk4_step_with_k1(&mut cl, t, &x, dt, &k1),
            Some(d) => match d.integrate(&mut cl, t, &x, t1) {
                Ok(v) => v,
                Err(_) => {
                    status = ExitStatus::IntegratorFailure { t };
                    break;
                }
            },
        };
        let (p, mut c) = split(&next);
        flags |= law.post_step(&mut c);
        next = join(&p, &c);
        k += 1;
        if let Some(s) = check_state(&next, t1, &cfg.references.eval(t1), &cfg.initial_state) {
            // Observe the failing state as far as it is finite so the log shows the divergence.
            if s.time().is_some() && next.iter().all(|v| v.is_finite()) {
                cl.m_p = schedule.mass_at_step(k);
                let (_, cap) = cl.eval(t1, &next);
                observe(observers, k, t1, &next, &cap, cl.m_p);
            }
            status = s;
            break;
        }
        x = next;
    }
    let result = RunResult {
        status,
        steps: k,
        t_end: k as f64 * dt,
        wall_s: start.elapsed().as_secs_f64(),
        flags,
    };
    for o in observers.iter_mut() {
        o.finish(&result);
    }
    result
}

/// Length of the closed-loop state, re-exported for users of [`StepView`].
pub const CLOSED_LOOP_LEN: usize = N_CL;
