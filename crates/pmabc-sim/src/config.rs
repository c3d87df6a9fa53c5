//! The resolved, validated run configuration that the runner consumes.
//!
//! Scenario files (TOML, [`crate::scenario`]) are parsed, validated and resolved into a
//! [`SimConfig`]; the runner never sees presets, overrides or file syntax. Everything here
//! is plain data with SI units.

use pmabc_core::control::{BacksteppingSettings, PidSettings, PmabcSettings, Se3Settings};
use pmabc_core::model::{ActuatorModel, OmegaPhiDef, PlantOptions, PlantState, VehicleParams};

/// Sinusoidal angular-acceleration disturbance, eq. (45): ϱᵢ(t) = aᵢ·sin(ω t + phase).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Amplitudes on roll, pitch, yaw [rad/s²] (paper: 1, 1, 1).
    pub amplitude: [f64; 3],
    /// Angular frequency ω [rad/s] (paper: 8π/25).
    pub omega: f64,
    /// Phase \[rad\] (paper: 0).
    pub phase: f64,
}

/// How the recoil impulse is split between the roll and pitch axes (spec §4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RecoilAxes {
    /// w_φ = w_θ = 1: both axes get the full impulse, as printed in (1).
    Both,
    /// One barrel at an azimuth \[rad\]: w_φ = sin(az), w_θ = cos(az).
    SingleGun {
        /// Barrel azimuth \[rad\], from +x_b toward −y_b (so that the kick and w_φ = sin az,
        /// w_θ = cos az belong to one barrel; see `Recoil::force`).
        azimuth: f64,
    },
}

/// One shot: a half-sine angular-deceleration pulse (spec §4.3).
///
/// `d_axis(t) = s_r·w_axis·(π·Δω_axis/(2T_r))·sin(π(t − t_r)/T_r)` on `[t_r, t_r + T_r]`,
/// with `Δω_axis = h_g·m_g·v_g/I_axis` from the true vehicle, so `∫d dt = s_r·w_axis·Δω`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recoil {
    /// Firing time t_r \[s\] (paper: 0.4).
    pub t0: f64,
    /// Pulse width T_r \[s\] (spec \[A\]: 0.01).
    pub width: f64,
    /// Severity s_r \[1\] (spec \[C\]: 1).
    pub severity: f64,
    /// Axis weights.
    pub axes: RecoilAxes,
    /// Add the translational kick −(J/m)·pulse along the barrel (J = m_g·v_g); off in the paper.
    pub translational: bool,
}

/// A payload event: from step index ceil(t/dt) on (the first step at or after t), the payload
/// mass is `mass` (spec §4.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadEvent {
    /// Event time \[s\]; applied at the step boundary k = ceil(t/dt) (`disturbance::event_step`).
    pub t: f64,
    /// Payload mass from then on \[kg\] (0 = dropped).
    pub mass: f64,
}

/// A constant or windowed user force/torque (the general injection API, for users' own
/// disturbances).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Injection {
    /// Start time \[s\].
    pub t_start: f64,
    /// End time \[s\] (exclusive; `f64::INFINITY` for "until the end").
    pub t_end: f64,
    /// Force in the inertial frame \[N\].
    pub force: [f64; 3],
    /// Torque about the body axes [N·m].
    pub torque: [f64; 3],
}

/// A user-defined disturbance: anything that acts on the plant as a function of time and
/// state (wind models, tethers, contact, a payload swinging on a rope…). The result is added
/// to the built-in disturbances at every right-hand-side evaluation.
///
/// ```
/// use pmabc_core::model::{ExternalInputs, PlantState};
/// use pmabc_sim::config::ExternalDisturbance;
/// /// Linear drag −c·v on the translational axes.
/// #[derive(Debug)]
/// struct Drag(f64);
/// impl ExternalDisturbance for Drag {
///     fn external(&self, _t: f64, x: &PlantState) -> ExternalInputs {
///         ExternalInputs { force: [-self.0 * x[1], -self.0 * x[3], -self.0 * x[5]], ..Default::default() }
///     }
/// }
/// let mut x = [0.0; 12];
/// x[1] = 2.0; // ẋ = 2 m/s
/// assert_eq!(Drag(0.5).external(0.0, &x).force[0], -1.0);
/// ```
pub trait ExternalDisturbance: Send + Sync + std::fmt::Debug {
    /// What acts on the plant at stage time `t` \[s\] and plant state `x`.
    fn external(&self, t: f64, x: &PlantState) -> pmabc_core::model::ExternalInputs;
}

/// User disturbances of a run (shared, so configurations stay cheap to clone). Two lists are
/// equal when they hold the same objects.
#[derive(Clone, Debug, Default)]
pub struct CustomDisturbances(pub Vec<std::sync::Arc<dyn ExternalDisturbance>>);

impl PartialEq for CustomDisturbances {
    fn eq(&self, other: &Self) -> bool {
        self.0.len() == other.0.len()
            && self
                .0
                .iter()
                .zip(&other.0)
                .all(|(a, b)| std::sync::Arc::ptr_eq(a, b))
    }
}

/// All disturbances and events of a run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Disturbances {
    /// Eq. (45) sinusoid, if any.
    pub sinusoid: Option<Sinusoid>,
    /// Shots.
    pub recoil: Vec<Recoil>,
    /// Payload schedule, sorted by time.
    pub payload: Vec<PayloadEvent>,
    /// Initial payload mass \[kg\].
    pub payload_initial: f64,
    /// User force/torque injections.
    pub injections: Vec<Injection>,
    /// Fire-control hold \[s\]: when given, the flight stack, which fires the gun itself, asks
    /// the controller to hold its parameter estimates from each shot's start until this long
    /// after the pulse ends ([`pmabc_core::control::Probe::hold_adaptation`]; docs/errata.md
    /// N6). Absent: no hold (the paper).
    pub fire_hold: Option<f64>,
    /// User disturbance models (library API; not expressible in scenario files).
    pub custom: CustomDisturbances,
}

/// A smooth C² step: `from + (to − from)·s((t − t0)/T)` with the quintic
/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (spec §4.6), held before t0 and after t0 + T.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuinticStep {
    /// Value before the move.
    pub from: f64,
    /// Value after the move.
    pub to: f64,
    /// Start time \[s\].
    pub t0: f64,
    /// Duration T \[s\] (> 0).
    pub duration: f64,
}

/// One scalar reference signal with analytic first and second derivatives.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// Constant.
    Constant(f64),
    /// `offset + amplitude·sin(ω t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// ω [rad/s].
        omega: f64,
        /// Phase \[rad\].
        phase: f64,
        /// Offset.
        offset: f64,
    },
    /// A sequence of quintic moves (each starts where the previous ended).
    Quintic(Vec<QuinticStep>),
}

/// References of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct References {
    /// z_d \[m\].
    pub z: Signal,
    /// φ_d \[rad\] (ignored when `position` is set).
    pub phi: Signal,
    /// θ_d \[rad\] (ignored when `position` is set).
    pub theta: Signal,
    /// ψ_d \[rad\].
    pub psi: Signal,
    /// (x_d, y_d) \[m\]: when set, the position loop (44) supplies φ_d, θ_d (scenario S2).
    pub position: Option<[Signal; 2]>,
    /// A trajectory: when set it supplies x_d, y_d, z_d and ψ_d (the fields above are then
    /// ignored; scenario files reject them next to it).
    pub trajectory: Option<crate::trajectory::Trajectory>,
}

/// Which control law flies.
// Built once per run and matched once; boxing the settings would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerConfig {
    /// PMABC under resolved settings (any preset, including ABC).
    Pmabc(PmabcSettings),
    /// Non-adaptive backstepping with a nominal model.
    Backstepping(BacksteppingSettings),
    /// Cascaded PID as in PX4 (a classical baseline).
    Pid(PidSettings),
    /// Geometric tracking on SE(3), Lee et al. 2010 (a classical baseline).
    Se3(Se3Settings),
}

impl ControllerConfig {
    /// The controller's nominal model of the vehicle.
    pub fn model(&self) -> VehicleParams {
        match self {
            ControllerConfig::Pmabc(s) => s.model,
            ControllerConfig::Backstepping(s) => s.model,
            ControllerConfig::Pid(s) => s.model,
            ControllerConfig::Se3(s) => s.model,
        }
    }
}

/// Integration scheme (spec §4.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegratorConfig {
    /// Fixed-step classical RK4 with step `dt`. Default.
    Rk4,
    /// Adaptive Dormand–Prince 5(4), for checking RK4; output still sampled every `dt`.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

/// Default attitude limit \[rad\]: Remark 2 requires |φ|, |θ| < π/2; the Euler-rate model and
/// Δ_z = C_θC_φ lose meaning well before, so 1.5 rad (86°) is where the spec stops.
pub const ATTITUDE_LIMIT: f64 = 1.5;
/// Default body-rate limit [rad/s] (RotorPy's over-spin limit).
pub const RATE_LIMIT: f64 = 100.0;
/// Default fly-away distance \[m\]: the tracking error beyond which a run counts as lost.
pub const FLY_AWAY: f64 = 100.0;

/// The health checks that stop a run (spec §2.10 step 11; the scenario's `[limits]`).
///
/// After every accepted step the runner checks the state against these limits, and at every
/// step start the command; the first violation ends the run with a typed
/// [`ExitStatus`](crate::runner::ExitStatus).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Stop when |φ| or |θ| reaches this \[rad\]; in (0, π/2) (Remark 2). Default
    /// [`ATTITUDE_LIMIT`].
    pub attitude: f64,
    /// Stop when |φ̇|, |θ̇| or |ψ̇| exceeds this [rad/s]; > 0. Default [`RATE_LIMIT`].
    pub rate: f64,
    /// Stop when the distance from the reference (from the start, horizontally, when the
    /// attitude is commanded directly) exceeds this \[m\]; > 0. Default [`FLY_AWAY`].
    pub fly_away: f64,
    /// Stop when the commanded U₁ ≤ 0 (Remark 1). Off only for pure mathematical checks with
    /// ideal actuators (the M10 altitude set-up commands U₁ < 0 for a few ms). Default true.
    pub positive_thrust: bool,
    /// Stop when a commanded rotor speed √(Ωᵢ²) from the inverse mixer exceeds this [rad/s]
    /// (rotor over-spin; with `rotor_limited` actuators the rotor would be clamped at Ω_max).
    /// `None` (default): not checked.
    pub rotor_speed: Option<f64>,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            attitude: ATTITUDE_LIMIT,
            rate: RATE_LIMIT,
            fly_away: FLY_AWAY,
            positive_thrust: true,
            rotor_speed: None,
        }
    }
}

/// A complete, validated run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Scenario name (for logs and summaries).
    pub name: String,
    /// True vehicle.
    pub vehicle: VehicleParams,
    /// Plant options (ÿ sign).
    pub plant: PlantOptions,
    /// Actuator model.
    pub actuator: ActuatorModel,
    /// Ω_Φ sign convention of the plant (must match the controller's, spec §1.5 gap 3).
    pub omega_phi_def: OmegaPhiDef,
    /// Disturbances and events.
    pub disturbances: Disturbances,
    /// References.
    pub references: References,
    /// Controller.
    pub controller: ControllerConfig,
    /// Integrator.
    pub integrator: IntegratorConfig,
    /// Step \[s\] (spec: 1e-4).
    pub dt: f64,
    /// Duration \[s\] (spec: 10).
    pub duration: f64,
    /// Log every N steps (spec: 10).
    pub log_every: u64,
    /// Master seed for any randomness.
    pub seed: u64,
    /// Initial plant state.
    pub initial_state: PlantState,
    /// The health checks that stop the run.
    pub limits: Limits,
    /// Wind acting on the vehicle ([`crate::wind`]); `None`: still air, no cost.
    pub wind: Option<crate::wind::Wind>,
    /// Sensor noise, latency and sample-and-hold ([`crate::sensors`]); `None`: the controller
    /// measures the true state in continuous time.
    pub sensors: Option<crate::sensors::SensorConfig>,
}

impl SimConfig {
    /// The recoil constant Q \[m\] of the configuration's controller (for reporting χ = d/Q).
    pub fn controller_q(&self) -> f64 {
        match &self.controller {
            ControllerConfig::Pmabc(s) => s.model.q(s.q_def),
            ControllerConfig::Backstepping(s) => s.model.q(pmabc_core::model::QDef::Eq3),
            ControllerConfig::Pid(s) => s.model.q(pmabc_core::model::QDef::Eq3),
            ControllerConfig::Se3(s) => s.model.q(pmabc_core::model::QDef::Eq3),
        }
    }

    /// The same run under another PMABC preset, with the preset's plant ÿ sign (what
    /// `pmabc run NAME --preset P` does). The controller's model is kept.
    pub fn with_preset(mut self, preset: pmabc_core::control::Preset) -> Self {
        let model = self.controller.model();
        self.controller = ControllerConfig::Pmabc(PmabcSettings::preset(preset, model));
        self.plant.y_accel = preset.plant_y_accel();
        self
    }
}
