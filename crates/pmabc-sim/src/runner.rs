//! The runner: owns time, events, the integration loop, health checks and observers.
//!
//! Time is always t_k = k·dt from the integer step index k (spec §4.4), never an accumulated
//! sum. At every step the closed loop is evaluated at (t_k, X_k); that evaluation is both what
//! observers see (metrics are computed at full step resolution, spec §4.7) and RK4's first
//! stage. After each accepted step the controller's post-step hook runs (discrete
//! re-projection, spec §2.4) and the new state is checked (spec §2.10 step 11).

use crate::closed_loop::{
    implied_rotor_speeds, rotors, split, Capture, ClState, ClosedLoop, N_CL, ROTOR,
};
use crate::config::{ControllerConfig, IntegratorConfig, SimConfig};
use crate::disturbance::{HoldSchedule, PayloadSchedule};
use crate::integrate::{rk4_step_with_k1_in_place, Dopri5};
use crate::sensors::LawUpdate;
use pmabc_core::control::settings::SettingsError;
use pmabc_core::control::{
    euler_update, Backstepping, Command, ControlLaw, CtrlState, Estimates, Measurement, Pid, Pmabc,
    Probe, Reference, RhsOut, RhsReport, Se3, StatusFlags, Truth,
};
use pmabc_core::model::{idx, Mixer, PlantState, NX};

pub use crate::config::{Limits, ATTITUDE_LIMIT, FLY_AWAY, RATE_LIMIT};

/// Smallest Dormand–Prince substep, as a fraction of dt: a problem that needs smaller steps
/// is too stiff for the explicit check integrator and stops with
/// [`ExitStatus::IntegratorFailure`] instead of taking billions of substeps (and t + h must
/// stay distinguishable from t up to the largest allowed t = 1e9·dt).
pub const DOPRI_MIN_STEP: f64 = 1e-4;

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
        /// Time \[s\].
        t: f64,
    },
    /// |φ| or |θ| reached [`Limits::attitude`] (Remark 2).
    AttitudeLimit {
        /// `phi` or `theta`.
        var: &'static str,
        /// Value \[rad\].
        value: f64,
        /// The limit \[rad\].
        limit: f64,
        /// Time \[s\].
        t: f64,
    },
    /// The commanded thrust U₁ was ≤ 0 (Remark 1).
    ThrustNonPositive {
        /// U₁ \[N\].
        u1: f64,
        /// Time \[s\].
        t: f64,
    },
    /// A body rate exceeded [`Limits::rate`].
    OverSpin {
        /// `dphi`, `dtheta` or `dpsi`.
        var: &'static str,
        /// Value [rad/s].
        value: f64,
        /// The limit [rad/s].
        limit: f64,
        /// Time \[s\].
        t: f64,
    },
    /// A commanded rotor speed (a rotor-speed state, under rotor dynamics) exceeded
    /// [`Limits::rotor_speed`].
    RotorOverSpin {
        /// Rotor number, 1 to 4.
        rotor: usize,
        /// Commanded (or, under rotor dynamics, actual) speed [rad/s].
        omega: f64,
        /// The limit [rad/s].
        limit: f64,
        /// Time \[s\].
        t: f64,
    },
    /// The tracking error exceeded [`Limits::fly_away`].
    FlyAway {
        /// Distance \[m\].
        distance: f64,
        /// The limit \[m\].
        limit: f64,
        /// Time \[s\].
        t: f64,
    },
    /// The adaptive integrator could not proceed.
    IntegratorFailure {
        /// Time \[s\].
        t: f64,
    },
}

impl ExitStatus {
    /// True for a completed run.
    pub fn is_ok(&self) -> bool {
        matches!(self, ExitStatus::Ok)
    }

    /// Short machine-readable kind: `ok`, `diverged`, `attitude_limit`, `thrust_nonpositive`,
    /// `over_spin`, `rotor_over_spin`, `fly_away`, `integrator_failure`.
    pub fn kind(&self) -> &'static str {
        match self {
            ExitStatus::Ok => "ok",
            ExitStatus::NonFinite { .. } => "diverged",
            ExitStatus::AttitudeLimit { .. } => "attitude_limit",
            ExitStatus::ThrustNonPositive { .. } => "thrust_nonpositive",
            ExitStatus::OverSpin { .. } => "over_spin",
            ExitStatus::RotorOverSpin { .. } => "rotor_over_spin",
            ExitStatus::FlyAway { .. } => "fly_away",
            ExitStatus::IntegratorFailure { .. } => "integrator_failure",
        }
    }

    /// Time at which the run stopped, if it did not complete \[s\].
    pub fn time(&self) -> Option<f64> {
        match *self {
            ExitStatus::Ok => None,
            ExitStatus::NonFinite { t, .. }
            | ExitStatus::AttitudeLimit { t, .. }
            | ExitStatus::ThrustNonPositive { t, .. }
            | ExitStatus::OverSpin { t, .. }
            | ExitStatus::RotorOverSpin { t, .. }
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
            ExitStatus::AttitudeLimit {
                var,
                value,
                limit,
                t,
            } => write!(
                f,
                "attitude_limit: |{var}| = {} rad >= {limit} rad at t={t:.4} s",
                fixed(value.abs(), 4)
            ),
            ExitStatus::ThrustNonPositive { u1, t } => write!(
                f,
                "thrust_nonpositive: U1 = {} N <= 0 at t={t:.4} s (Remark 1)",
                fixed(*u1, 4)
            ),
            ExitStatus::OverSpin {
                var,
                value,
                limit,
                t,
            } => write!(
                f,
                "over_spin: |{var}| = {} rad/s > {limit} rad/s at t={t:.4} s",
                fixed(value.abs(), 3)
            ),
            ExitStatus::RotorOverSpin {
                rotor,
                omega,
                limit,
                t,
            } => write!(
                f,
                "rotor_over_spin: rotor {rotor} commanded {} rad/s > {limit} rad/s at t={t:.4} s",
                fixed(*omega, 1)
            ),
            ExitStatus::FlyAway { distance, limit, t } => write!(
                f,
                "fly_away: tracking error {} m > {limit} m at t={t:.4} s",
                fixed(*distance, 2)
            ),
            ExitStatus::IntegratorFailure { t } => {
                write!(f, "integrator_failure: step size underflow at t={t:.4} s")
            }
        }
    }
}

/// `v` with `digits` decimals, or in exponent form beyond 1e6 (a diverged value stays short).
fn fixed(v: f64, digits: usize) -> String {
    if v.abs() >= 1e6 {
        format!("{v:.digits$e}")
    } else {
        format!("{v:.digits$}")
    }
}

/// What a run returns.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// Why it ended.
    pub status: ExitStatus,
    /// Steps taken.
    pub steps: u64,
    /// Last time reached \[s\].
    pub t_end: f64,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// Union of every controller flag raised during the run.
    pub flags: StatusFlags,
}

/// One observed instant: the state at t_k and the closed-loop evaluation there.
pub struct StepView<'a> {
    /// Step index k.
    pub k: u64,
    /// t_k = k·dt \[s\].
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
    /// Payload mass during the step \[kg\].
    pub m_p: f64,
    /// The run's configuration.
    pub cfg: &'a SimConfig,
    /// True for the failing step of a stopped run, the last one observed (logs keep it even
    /// when it is not on their logging interval).
    pub last: bool,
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
    /// Cascaded PID (PX4 structure).
    Pid(Pid),
    /// Geometric tracking on SE(3).
    Se3(Se3),
}

impl AnyLaw {
    /// Build the law a configuration asks for.
    pub fn build(cfg: &SimConfig) -> Result<Self, SettingsError> {
        Ok(match &cfg.controller {
            ControllerConfig::Pmabc(s) => AnyLaw::Pmabc(Pmabc::new(*s)?),
            ControllerConfig::Backstepping(s) => AnyLaw::Backstepping(Backstepping::new(*s)?),
            ControllerConfig::Pid(s) => AnyLaw::Pid(Pid::new(*s)?),
            ControllerConfig::Se3(s) => AnyLaw::Se3(Se3::new(*s)?),
        })
    }
}

impl ControlLaw for AnyLaw {
    fn initial_state(&self) -> CtrlState {
        match self {
            AnyLaw::Pmabc(l) => l.initial_state(),
            AnyLaw::Backstepping(l) => l.initial_state(),
            AnyLaw::Pid(l) => l.initial_state(),
            AnyLaw::Se3(l) => l.initial_state(),
        }
    }
    fn initial_state_at(&self, meas: &Measurement) -> CtrlState {
        match self {
            AnyLaw::Pmabc(l) => l.initial_state_at(meas),
            AnyLaw::Backstepping(l) => l.initial_state_at(meas),
            AnyLaw::Pid(l) => l.initial_state_at(meas),
            AnyLaw::Se3(l) => l.initial_state_at(meas),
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
            AnyLaw::Pid(l) => l.rhs(t, meas, xc, r, probe),
            AnyLaw::Se3(l) => l.rhs(t, meas, xc, r, probe),
        }
    }
    #[inline(always)]
    fn rhs_into<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
        dxc: &mut CtrlState,
    ) -> RhsReport {
        match self {
            AnyLaw::Pmabc(l) => l.rhs_into(t, meas, xc, r, probe, dxc),
            AnyLaw::Backstepping(l) => l.rhs_into(t, meas, xc, r, probe, dxc),
            AnyLaw::Pid(l) => l.rhs_into(t, meas, xc, r, probe, dxc),
            AnyLaw::Se3(l) => l.rhs_into(t, meas, xc, r, probe, dxc),
        }
    }
    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        match self {
            AnyLaw::Pmabc(l) => l.post_step(xc),
            AnyLaw::Backstepping(l) => l.post_step(xc),
            AnyLaw::Pid(l) => l.post_step(xc),
            AnyLaw::Se3(l) => l.post_step(xc),
        }
    }
    fn estimates(&self, meas: &Measurement, xc: &CtrlState) -> Estimates {
        match self {
            AnyLaw::Pmabc(l) => l.estimates(meas, xc),
            AnyLaw::Backstepping(l) => l.estimates(meas, xc),
            AnyLaw::Pid(l) => l.estimates(meas, xc),
            AnyLaw::Se3(l) => l.estimates(meas, xc),
        }
    }
    fn expected(&self, meas: &Measurement, truth: &Truth) -> Estimates {
        match self {
            AnyLaw::Pmabc(l) => l.expected(meas, truth),
            AnyLaw::Backstepping(l) => l.expected(meas, truth),
            AnyLaw::Pid(l) => l.expected(meas, truth),
            AnyLaw::Se3(l) => l.expected(meas, truth),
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
        AnyLaw::Pid(l) => run_law(cfg, &l, observers),
        AnyLaw::Se3(l) => run_law(cfg, &l, observers),
    })
}

/// Number of steps N = round(duration/dt).
pub fn step_count(cfg: &SimConfig) -> u64 {
    (cfg.duration / cfg.dt).round() as u64
}

/// The state checks after an accepted step at time `t`: non-finite values, then the attitude,
/// body-rate and fly-away limits. The fly-away distance is measured from the position
/// reference, or, when the attitude is commanded directly, in altitude only (then x and y
/// drift by design, spec §4.1).
pub fn check_state(
    x: &ClState,
    t: f64,
    reference: &Reference,
    limits: &Limits,
) -> Option<ExitStatus> {
    // One branch-free pass first (almost every step is finite); the position only on failure.
    let first_bad = if pmabc_core::math::all_finite(x) {
        None
    } else {
        x.iter().position(|v| !v.is_finite())
    };
    if let Some(i) = first_bad {
        let var = if i < NX {
            STATE_NAMES[i].to_string()
        } else if i >= crate::closed_loop::ROTOR {
            format!("omega{}", i - crate::closed_loop::ROTOR + 1)
        } else {
            format!("controller state {}", i - NX)
        };
        return Some(ExitStatus::NonFinite { var, t });
    }
    for (var, i) in [("phi", idx::PHI), ("theta", idx::THETA)] {
        if x[i].abs() >= limits.attitude {
            return Some(ExitStatus::AttitudeLimit {
                var,
                value: x[i],
                limit: limits.attitude,
                t,
            });
        }
    }
    for (var, i) in [
        ("dphi", idx::DPHI),
        ("dtheta", idx::DTHETA),
        ("dpsi", idx::DPSI),
    ] {
        if x[i].abs() > limits.rate {
            return Some(ExitStatus::OverSpin {
                var,
                value: x[i],
                limit: limits.rate,
                t,
            });
        }
    }
    // Without a position reference x and y drift by design (spec §4.1: the attitude
    // references are direct), so only the altitude error counts; S1 drifts ≈ 1.4 m/s and a
    // horizontal test would end any such run after about a minute.
    let (ex, ey) = match reference.xy {
        Some([rx, ry]) => (x[idx::X] - rx.r, x[idx::Y] - ry.r),
        None => (0.0, 0.0),
    };
    // hypot: no overflow to inf for large but finite errors.
    let ez = x[idx::Z] - reference.z.r;
    // The 1-norm bounds the 2-norm, so a 1-norm inside the limit (with a margin of 1e-12 for
    // the rounding of this sum and of the two hypot calls, a few ulps) proves the vehicle
    // inside without the two hypot calls; NaN fails the test and takes the exact path.
    if (ex.abs() + ey.abs() + ez.abs()) * (1.0 + 1e-12) <= limits.fly_away {
        return None;
    }
    let d = libm::hypot(libm::hypot(ex, ey), ez);
    if d > limits.fly_away {
        return Some(ExitStatus::FlyAway {
            distance: d,
            limit: limits.fly_away,
            t,
        });
    }
    None
}

/// The controller slots of the closed-loop state and of its derivative.
fn ctrl_parts<'a>(
    x: &'a mut ClState,
    dx: &'a mut ClState,
) -> (&'a mut CtrlState, &'a mut CtrlState) {
    let c = (&mut x[NX..ROTOR])
        .try_into()
        .expect("NC controller states");
    let d = (&mut dx[NX..ROTOR])
        .try_into()
        .expect("NC controller states");
    (c, d)
}

/// The command checks at a step start (time `t`): a non-finite command, U₁ ≤ 0 (when
/// [`Limits::positive_thrust`]) and, with `mixer` given, a commanded rotor speed beyond
/// [`Limits::rotor_speed`].
pub fn check_command(
    cmd: &Command,
    t: f64,
    limits: &Limits,
    mixer: Option<&Mixer>,
) -> Option<ExitStatus> {
    const NAMES: [&str; 4] = ["u1", "u2", "u3", "u4"];
    if let Some(i) = cmd.u.iter().position(|v| !v.is_finite()) {
        return Some(ExitStatus::NonFinite {
            var: NAMES[i].to_string(),
            t,
        });
    }
    if !cmd.omega_phi.is_finite() {
        return Some(ExitStatus::NonFinite {
            var: "omega_phi".to_string(),
            t,
        });
    }
    if limits.positive_thrust && cmd.u[0] <= 0.0 {
        return Some(ExitStatus::ThrustNonPositive { u1: cmd.u[0], t });
    }
    if let (Some(limit), Some(m)) = (limits.rotor_speed, mixer) {
        let w2 = m.inverse(&cmd.u);
        if let Some(i) = w2.iter().position(|w| *w > limit * limit) {
            return Some(ExitStatus::RotorOverSpin {
                rotor: i + 1,
                omega: w2[i].sqrt(),
                limit,
                t,
            });
        }
    }
    None
}

/// The rotor-state over-spin check at a step start (time `t`): a rotor speed state beyond
/// [`Limits::rotor_speed`] (used instead of the command's speeds under rotor dynamics).
pub fn check_rotor_states(omega: &[f64; 4], t: f64, limits: &Limits) -> Option<ExitStatus> {
    let limit = limits.rotor_speed?;
    omega
        .iter()
        .position(|w| w.abs() > limit)
        .map(|i| ExitStatus::RotorOverSpin {
            rotor: i + 1,
            omega: omega[i],
            limit,
            t,
        })
}

/// The first non-finite number among what observers are shown besides the state: the
/// estimates and their true values, the applied command, the disturbances and the references.
///
/// Almost every step is finite, so one branch-free pass over every value ([`outputs_finite`])
/// decides; only when it fails does the ordered search name the first bad group (the
/// references, then the groups in the order below).
pub fn non_finite_output(
    cap: &Capture,
    est: &Estimates,
    truth: &Estimates,
) -> Option<&'static str> {
    if outputs_finite(cap, est, truth) {
        return None;
    }
    first_non_finite_output(cap, est, truth)
}

/// An OR over the values fed to it of |v|'s bits plus 2⁵² (the lowest exponent bit): the sum
/// carries into bit 63 exactly when the exponent field is all ones, i.e. when v is ±∞ or NaN
/// (IEEE 754 binary64: |v| ≥ 0x7FF0_0000_0000_0000 ⇔ not finite), and |v| < 2⁶³ never
/// carries further. Integer operations with a one-cycle dependency chain, where a sum of
/// v − v chains four-cycle additions, so the check of ≈ 100 values per observed step does not
/// wait on its own latency.
struct FiniteFold {
    acc: u64,
}

impl FiniteFold {
    const ABS: u64 = !(1 << 63);
    const EXP_LSB: u64 = 1 << 52;

    #[inline(always)]
    fn add(&mut self, s: &[f64]) {
        for v in s {
            self.acc |= (v.to_bits() & Self::ABS) + Self::EXP_LSB;
        }
    }

    /// True when every value fed so far is finite.
    #[inline(always)]
    fn finite(&self) -> bool {
        self.acc >> 63 == 0
    }

    #[inline(always)]
    fn ref3(&mut self, q: &pmabc_core::control::Ref3) {
        self.add(&[q.r, q.rd, q.rdd]);
    }
}

/// True when every value [`non_finite_output`] examines is finite: the same values, in one
/// branch-free pass.
#[inline]
pub fn outputs_finite(cap: &Capture, est: &Estimates, truth: &Estimates) -> bool {
    let r = &cap.reference;
    let mut f = FiniteFold { acc: 0 };
    for q in [&r.z, &r.phi, &r.theta, &r.psi] {
        f.ref3(q);
    }
    if let Some([a, b]) = &r.xy {
        f.ref3(a);
        f.ref3(b);
    }
    for q in &cap.att_ref {
        f.ref3(q);
    }
    f.add(&cap.u_applied);
    let e = &cap.ext;
    for s in [&e.force[..], &e.torque, &e.rho, &e.recoil] {
        f.add(s);
    }
    for m in [est, truth] {
        f.add(&m.beta_phi);
        f.add(&m.beta_theta);
        f.add(&m.beta_psi);
        f.add(&m.rho);
        f.add(&m.chi);
        f.add(&m.d);
        f.add(&[m.beta_z2, m.m_p, m.mass]);
        f.add(&m.f);
    }
    // The true values' f_mass is not shown (their f is), so it is not examined either.
    f.add(&[est.f_mass]);
    f.finite()
}

/// The ordered search of [`non_finite_output`]: the first non-finite group, by name.
fn first_non_finite_output(
    cap: &Capture,
    est: &Estimates,
    truth: &Estimates,
) -> Option<&'static str> {
    let r = &cap.reference;
    let bad =
        |q: &pmabc_core::control::Ref3| !(q.r.is_finite() && q.rd.is_finite() && q.rdd.is_finite());
    if [r.z, r.phi, r.theta, r.psi].iter().any(bad)
        || r.xy.iter().flatten().any(bad)
        || cap.att_ref.iter().any(bad)
    {
        return Some("reference");
    }
    let groups: [(&'static str, &[f64]); 26] = [
        ("u_applied", &cap.u_applied),
        ("disturbance force", &cap.ext.force),
        ("disturbance torque", &cap.ext.torque),
        ("disturbance rho", &cap.ext.rho),
        ("disturbance recoil", &cap.ext.recoil),
        ("beta_phi_hat", &est.beta_phi),
        ("beta_theta_hat", &est.beta_theta),
        ("beta_psi_hat", &est.beta_psi),
        ("rho_hat", &est.rho),
        ("chi_hat", &est.chi),
        ("d_hat", &est.d),
        ("beta_z2_hat", std::slice::from_ref(&est.beta_z2)),
        ("m_p_hat", std::slice::from_ref(&est.m_p)),
        ("mass_hat", std::slice::from_ref(&est.mass)),
        ("f", &est.f),
        ("f_mass", std::slice::from_ref(&est.f_mass)),
        ("beta_phi", &truth.beta_phi),
        ("beta_theta", &truth.beta_theta),
        ("beta_psi", &truth.beta_psi),
        ("rho", &truth.rho),
        ("chi", &truth.chi),
        ("d", &truth.d),
        ("beta_z2", std::slice::from_ref(&truth.beta_z2)),
        ("m_p", std::slice::from_ref(&truth.m_p)),
        ("mass", std::slice::from_ref(&truth.mass)),
        ("f (truth)", &truth.f),
    ];
    groups
        .iter()
        .find(|(_, v)| v.iter().any(|x| !x.is_finite()))
        .map(|(name, _)| *name)
}

/// Run a configuration with a given law (generic, so benchmarks and tests avoid dispatch).
pub fn run_law<C: ControlLaw>(
    cfg: &SimConfig,
    law: &C,
    observers: &mut [&mut dyn Observer],
) -> RunResult {
    run_law_with(cfg, law, observers, &cfg.limits)
}

/// [`run_law`] with explicit health-check limits instead of the configuration's.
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
    let mut holds = HoldSchedule::new(&cfg.disturbances);
    let mut cl = ClosedLoop::new(cfg, law);
    let mut x = cl.initial_state();
    let mut dopri = match cfg.integrator {
        IntegratorConfig::Dopri5 { rtol, atol } => Some(Dopri5 {
            h_min: DOPRI_MIN_STEP * dt,
            ..Dopri5::new(rtol, atol, dt)
        }),
        IntegratorConfig::Rk4 => None,
    };
    // With rotor states the over-spin check reads the rotor speeds themselves (at the step
    // start, like the command check); otherwise the speeds the command asks for.
    let rotor_states = cfg.actuator.has_rotor_states();
    let mixer = limits
        .rotor_speed
        .filter(|_| !rotor_states)
        .map(|_| Mixer::new(&cfg.vehicle, cfg.omega_phi_def));
    let mut wind = cfg
        .wind
        .as_ref()
        .map(|w| crate::wind::WindState::new(w, dt, cfg.seed));
    let mut sensors = cfg
        .sensors
        .as_ref()
        .map(|s| crate::sensors::Sensors::new(s, dt, cfg.seed));
    // Flight code (`sensors.update = "discrete"`): the law's state takes one Euler step of the
    // controller's period M·dt at each sample (M whole, as the sensors' clock counts it).
    let discrete_period = cfg.sensors.as_ref().and_then(|s| {
        (s.rate_hz.is_some() && s.update == LawUpdate::Discrete)
            .then(|| s.steps_per_sample(dt) as f64 * dt)
    });
    let mut flags = StatusFlags::NONE;
    let mut status = ExitStatus::Ok;
    let mut k = 0u64;
    let log_mixer = Mixer::new(&cfg.vehicle, cfg.omega_phi_def);
    let observe = |observers: &mut [&mut dyn Observer],
                   k: u64,
                   t: f64,
                   x: &ClState,
                   cap: &mut Capture,
                   m_p: f64,
                   last: bool| {
        if observers.is_empty() {
            return None;
        }
        // In place: the caller's capture is rewritten by the next evaluation (no copy).
        implied_rotor_speeds(&cfg.actuator, &log_mixer, cap);
        let cap = &*cap;
        // Borrowed, not copied (`split` copies the 44 values).
        let p: &PlantState = x[..NX].try_into().expect("NX plant states");
        let c: &CtrlState = x[NX..ROTOR].try_into().expect("NC controller states");
        let meas = Measurement::from_state(*p);
        let est = law.estimates(&meas, c);
        let truth = law.expected(&meas, &Truth::from_vehicle(&cfg.vehicle, m_p));
        // Observers (logs, metrics) only ever see finite numbers.
        if let Some(var) = non_finite_output(cap, &est, &truth) {
            return Some(var);
        }
        let v = StepView {
            k,
            t,
            x: p,
            xc: c,
            cap,
            est: &est,
            truth: &truth,
            m_p,
            cfg,
            last,
        };
        for o in observers.iter_mut() {
            o.observe(&v);
        }
        None
    };
    // One capture, one k1 and one RK4 stage buffer for the whole run, overwritten at every
    // step (no zero-fill or copy per step).
    let mut cap = Capture::default();
    let mut k1 = [0.0; N_CL];
    let mut scratch = [0.0; N_CL];
    loop {
        let t = k as f64 * dt;
        cl.m_p = schedule.mass_at_step(k);
        cl.hold = holds.held_at(t);
        // Wind and sensors advance once per step and are held over its stages (crate::wind,
        // crate::sensors); in sample-and-hold mode the command of a sample step is latched.
        if let Some(w) = wind.as_mut() {
            cl.env.wind = Some(w.advance(t));
        }
        let latch = match sensors.as_mut() {
            Some(s) => s.begin_step(k, &split(&x).0, &mut cl.env),
            None => false,
        };
        if k == 0 && sensors.is_some() {
            // The law's filters start at its first measurement (bias, noise and all), not at
            // the true initial state (`ClosedLoop::initial_law_state_measured`).
            let xc = cl.initial_law_state_measured(&x);
            x[NX..ROTOR].copy_from_slice(&xc);
        }
        if latch {
            // A sample: the law is evaluated (flight code included) at the new measurement.
            cl.env.law = None;
        }
        cl.eval_capture_into(t, &x, &mut k1, &mut cap);
        if latch {
            cl.env.command = Some(cap.cmd);
        }
        flags |= cap.flags;
        let mut bad = check_command(&cap.cmd, t, limits, mixer.as_ref());
        if bad.is_none() && rotor_states {
            bad = check_rotor_states(&rotors(&x), t, limits);
        }
        // A non-finite command is not observed, so logs and metrics stay finite.
        if !matches!(bad, Some(ExitStatus::NonFinite { .. })) {
            if let Some(var) = observe(observers, k, t, &x, &mut cap, cl.m_p, bad.is_some()) {
                status = ExitStatus::NonFinite {
                    var: var.to_string(),
                    t,
                };
                break;
            }
        }
        if let Some(s) = bad {
            status = s;
            break;
        }
        if k == n {
            break;
        }
        let t1 = (k + 1) as f64 * dt;
        if let (true, Some(period)) = (latch, discrete_period) {
            // Flight code's update at its sample, after the sample was observed at its own
            // state: one Euler step of the law's state over the period, then the plant alone
            // (k1's controller part is zero, and so is every stage's) under the held command.
            let (c, dxc) = ctrl_parts(&mut x, &mut k1);
            flags |= euler_update(law, c, dxc, period);
            dxc.fill(0.0);
            cl.env.law = Some(RhsReport {
                cmd: cap.cmd,
                flags: cap.flags,
                att_ref: cap.att_ref,
            });
        }
        match dopri.as_mut() {
            // The new state overwrites x in place (no copy of it back at the end of the step).
            None => rk4_step_with_k1_in_place(&mut cl, t, &mut x, dt, &k1, &mut scratch),
            Some(d) => match d.integrate(&mut cl, t, &x, t1) {
                Ok(v) => x = v,
                Err(_) => {
                    status = ExitStatus::IntegratorFailure { t };
                    break;
                }
            },
        }
        if discrete_period.is_none() {
            // The law's hook works on the controller slots in place; the rotor states are
            // untouched. (Flight code's state did not move over the step: its hook ran at the
            // sample, in `euler_update`.)
            let c: &mut CtrlState = (&mut x[NX..ROTOR])
                .try_into()
                .expect("NC controller states");
            flags |= law.post_step(c);
        }
        k += 1;
        // The reference at t1 from the closed loop's time cache: the next step's first
        // evaluation is at t1 too, so it is evaluated once for both (its z and xy are those
        // of `References::eval_position`).
        if let Some(s) = check_state(&x, t1, cl.reference_at(t1), limits) {
            // Observe the failing state as far as it is finite so the log shows the divergence.
            if s.time().is_some() && x.iter().all(|v| v.is_finite()) {
                cl.m_p = schedule.mass_at_step(k);
                cl.hold = holds.held_at(t1);
                let (_, mut cap) = cl.eval(t1, &x);
                if cap.cmd.u.iter().all(|v| v.is_finite()) && cap.cmd.omega_phi.is_finite() {
                    // Not observed when an output would not be finite; the status stands.
                    let _ = observe(observers, k, t1, &x, &mut cap, cl.m_p, true);
                }
            }
            status = s;
            break;
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use pmabc_core::control::Ref3;
    use pmabc_core::model::{OmegaPhiDef, VehicleParams};

    fn level(z: f64) -> Reference {
        Reference {
            z: Ref3::hold(z),
            phi: Ref3::hold(0.0),
            theta: Ref3::hold(0.0),
            psi: Ref3::hold(0.0),
            xy: None,
        }
    }

    fn state(i: usize, v: f64) -> ClState {
        let mut x = [0.0; crate::closed_loop::N_CL];
        x[i] = v;
        x
    }

    #[test]
    fn state_limits_are_the_configured_ones_with_their_boundaries() {
        let l = Limits {
            attitude: 0.5,
            rate: 3.0,
            fly_away: 2.0,
            ..Limits::default()
        };
        let r = level(0.0);
        let check = |x: &ClState| check_state(x, 1.0, &r, &l);
        // Attitude: |value| >= limit stops (Remark 2 needs < π/2 strictly).
        assert_eq!(check(&state(idx::THETA, 0.4999)), None);
        assert!(matches!(
            check(&state(idx::THETA, -0.5)),
            Some(ExitStatus::AttitudeLimit {
                var: "theta",
                limit: 0.5,
                ..
            })
        ));
        // Rates: only beyond the limit.
        assert_eq!(check(&state(idx::DPSI, 3.0)), None);
        assert!(matches!(
            check(&state(idx::DPSI, -3.01)),
            Some(ExitStatus::OverSpin { var: "dpsi", .. })
        ));
        // Fly-away without a position reference: altitude only (x, y drift by design, spec
        // §4.1), so 1 km of drift is fine and 4 m of altitude error is 4 m.
        assert_eq!(check(&state(idx::X, 1e3)), None);
        let mut x = state(idx::X, 3.0);
        x[idx::Z] = 4.0;
        match check(&x) {
            Some(ExitStatus::FlyAway { distance, limit, t }) => {
                assert_eq!((distance, limit, t), (4.0, 2.0, 1.0))
            }
            other => panic!("{other:?}"),
        }
        // With a position reference at the origin: the 3-4-5 triangle in x and z, 5 m > 2 m;
        // and the reference moves the origin of the distance.
        let mut at_origin = level(0.0);
        at_origin.xy = Some([Ref3::hold(0.0), Ref3::hold(0.0)]);
        match check_state(&x, 1.0, &at_origin, &l) {
            Some(ExitStatus::FlyAway { distance, .. }) => assert_eq!(distance, 5.0),
            other => panic!("{other:?}"),
        }
        let mut near = level(4.0);
        near.xy = Some([Ref3::hold(3.0), Ref3::hold(0.0)]);
        assert_eq!(check_state(&x, 1.0, &near, &l), None);
        // Non-finite beats everything and names the variable.
        let mut x = state(idx::PHI, 1.4);
        x[NX + 2] = f64::NAN;
        assert_eq!(
            check(&x),
            Some(ExitStatus::NonFinite {
                var: "controller state 2".into(),
                t: 1.0
            })
        );
    }

    #[test]
    fn command_checks_non_finite_thrust_and_rotor_speed() {
        let p = VehicleParams::table1();
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        let hover = Command {
            u: [p.m_o * p.g, 0.0, 0.0, 0.0],
            omega_phi: 0.0,
        };
        let l = Limits::default();
        assert_eq!(check_command(&hover, 0.0, &l, Some(&m)), None);
        let nan = Command {
            u: [1.0, 0.0, f64::NAN, 0.0],
            ..hover
        };
        assert_eq!(
            check_command(&nan, 0.5, &l, None),
            Some(ExitStatus::NonFinite {
                var: "u3".into(),
                t: 0.5
            })
        );
        let zero = Command {
            u: [0.0; 4],
            ..hover
        };
        assert!(matches!(
            check_command(&zero, 0.0, &l, None),
            Some(ExitStatus::ThrustNonPositive { u1: 0.0, .. })
        ));
        let off = Limits {
            positive_thrust: false,
            ..l
        };
        assert_eq!(check_command(&zero, 0.0, &off, None), None);
        // At hover every rotor turns at √(m g/(4k)); a limit just below that trips on rotor 1.
        let w = (p.m_o * p.g / (4.0 * p.k)).sqrt();
        let tight = Limits {
            rotor_speed: Some(w * (1.0 - 1e-9)),
            ..l
        };
        match check_command(&hover, 0.0, &tight, Some(&m)) {
            Some(ExitStatus::RotorOverSpin { rotor, omega, .. }) => {
                assert_eq!(rotor, 1);
                assert!((omega - w).abs() <= 1e-9 * w, "{omega} vs {w}");
            }
            other => panic!("{other:?}"),
        }
        let loose = Limits {
            rotor_speed: Some(w * (1.0 + 1e-9)),
            ..l
        };
        assert_eq!(check_command(&hover, 0.0, &loose, Some(&m)), None);
    }

    #[test]
    fn messages_name_the_variable_the_value_the_limit_and_the_time() {
        let s = ExitStatus::AttitudeLimit {
            var: "phi",
            value: -1.2,
            limit: 1.2,
            t: 0.25,
        };
        assert_eq!(
            s.to_string(),
            "attitude_limit: |phi| = 1.2000 rad >= 1.2 rad at t=0.2500 s"
        );
        assert_eq!((s.kind(), s.time()), ("attitude_limit", Some(0.25)));
        let s = ExitStatus::RotorOverSpin {
            rotor: 3,
            omega: 9100.0,
            limit: 9077.0,
            t: 0.04,
        };
        assert_eq!(
            s.to_string(),
            "rotor_over_spin: rotor 3 commanded 9100.0 rad/s > 9077 rad/s at t=0.0400 s"
        );
        assert_eq!(s.kind(), "rotor_over_spin");
        // A diverged value is shown in exponent form, not as 65 digits.
        let s = ExitStatus::AttitudeLimit {
            var: "phi",
            value: 2.0713560562339602e64,
            limit: 1.5,
            t: 1e-4,
        };
        assert_eq!(
            s.to_string(),
            "attitude_limit: |phi| = 2.0714e64 rad >= 1.5 rad at t=0.0001 s"
        );
    }
}
