//! The scenario file schema: plain serde structs mirroring the TOML layout.
//!
//! Every struct denies unknown fields, every field has a default in code (the
//! `Default` impls below; the defaults are spec §4 values unless stated), and every enum
//! with data is `kind`-tagged (a bare string is accepted for variants without data, see
//! `super::tagged`). Nothing here is validated: [`Scenario::resolve`] does that.
//!
//! Fields that *inherit* (vehicle fields from `vehicle.set`, controller switches and gains from
//! `controller.preset`, `plant.y_accel` from the preset, `controller.model` from the true
//! vehicle) are `Option`s: absent means "take the inherited value".

use super::tagged::{opt_tagged, tagged};
use pmabc_core::control::settings::{
    AccelSource, AlphaDotForm, AltUpdateSign, AltitudeGains, AltitudeStructure, AttitudeGains,
    DiForm, DistEstLaw, MassBounds, MassLaw, PitchGyroSign, PositionGains, PositionToAngle,
    ProjectionMode, ProjectionSet, SignSource, Switches,
};
use pmabc_core::control::{PidSettings, Preset, Se3Settings};
use pmabc_core::model::{
    ActuatorModel, OmegaPhiDef, OmegaPhiEval, ParamSet, QDef, VehicleParams, YAccelSign,
};
use serde::{Deserialize, Serialize};

/// Generates a struct of optional overrides of a core settings struct: one `Option` per
/// field, with the same name and type, plus `apply_to` (write the given ones into a base),
/// `full` (all given, from a complete value), `given` (names of the fields present) and
/// `FIELDS` (name and doc line of every field, used for the comments of printed files).
macro_rules! overrides {
    (
        $(#[$m:meta])*
        pub struct $name:ident => $target:ty
        $([ $(#[doc = $xdoc:literal] $xfield:ident : $xty:ty),* $(,)? ])?
        {
            $(
                #[doc = $doc:literal]
                $(#[serde($($sa:tt)*)])?
                $field:ident : $ty:ty
            ),* $(,)?
        }
    ) => {
        $(#[$m])*
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $($(
                #[doc = $xdoc]
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $xfield: Option<$xty>,
            )*)?
            $(
                #[doc = $doc]
                // The doc line is also FIELDS' text, printed verbatim as a TOML comment by
                // `pmabc scenario print`: its units stay `[m]`, which rustdoc reads as links.
                #[allow(rustdoc::broken_intra_doc_links)]
                #[serde(default, skip_serializing_if = "Option::is_none" $(, $($sa)*)?)]
                pub $field: Option<$ty>,
            )*
        }

        impl $name {
            /// Name and doc line (unit first) of every field that overrides a field of the
            /// target struct, in file order.
            pub const FIELDS: &'static [(&'static str, &'static str)] = &[$((stringify!($field), $doc.trim_ascii())),*];

            /// Write every given field into `base`.
            pub fn apply_to(&self, base: &mut $target) {
                $(if let Some(v) = &self.$field { base.$field = v.clone(); })*
            }

            /// Every overriding field given, taken from a complete value.
            pub fn full(from: &$target) -> Self {
                Self { $($($xfield: None,)*)? $($field: Some(from.$field.clone())),* }
            }

            /// Names of the fields that are given.
            pub fn given(&self) -> Vec<&'static str> {
                let mut v = Vec::new();
                $($(if self.$xfield.is_some() { v.push(stringify!($xfield)); })*)?
                $(if self.$field.is_some() { v.push(stringify!($field)); })*
                v
            }

            /// True when no field is given (the whole table may be left out).
            pub fn is_empty(&self) -> bool {
                self.given().is_empty()
            }
        }
    };
}

/// A scenario file: everything that defines one simulated flight (spec §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Scenario name, used in logs and summaries (default `"unnamed"`).
    pub name: String,
    /// One-line description (default empty).
    pub description: String,
    /// Simulated time T \[s\] (spec §4.7: 10). Must be > 0.
    pub duration: f64,
    /// Integration step dt \[s\] (spec §4.7: 1e-4). Must be in (0, 0.01].
    pub dt: f64,
    /// Integrator (default `rk4`).
    #[serde(deserialize_with = "tagged")]
    pub integrator: IntegratorSpec,
    /// Log every N steps \[1\] (spec §4.7: 10, i.e. 1 ms). Must be ≥ 1.
    pub log_every: u64,
    /// Master seed of any randomness \[1\] (default 0).
    pub seed: u64,
    /// The health checks that stop the run (spec §2.10 step 11).
    pub limits: LimitsSpec,
    /// The true vehicle.
    pub vehicle: VehicleSpec,
    /// Plant options.
    pub plant: PlantSpec,
    /// Initial plant state.
    pub initial: InitialSpec,
    /// Disturbances: eq. (45) sinusoid, recoil shots, user force/torque injections.
    pub disturbances: DisturbanceSpec,
    /// Discrete events: the payload schedule.
    pub events: EventSpec,
    /// Reference trajectories.
    pub references: ReferenceSpec,
    /// The controller.
    pub controller: ControllerSpec,
    /// Sensor noise, latency and controller rate ([`super::env`]); absent: the true state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<super::env::SensorSpec>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "unnamed".to_owned(),
            description: String::new(),
            duration: 10.0,
            dt: 1e-4,
            integrator: IntegratorSpec::default(),
            log_every: 10,
            seed: 0,
            limits: LimitsSpec::default(),
            vehicle: VehicleSpec::default(),
            plant: PlantSpec::default(),
            initial: InitialSpec::default(),
            disturbances: DisturbanceSpec::default(),
            events: EventSpec::default(),
            references: ReferenceSpec::default(),
            controller: ControllerSpec::default(),
            sensors: None,
        }
    }
}

/// The health checks that stop a run: the runner checks every accepted step (state limits)
/// and every step start (the command) and ends the run with a typed exit status.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSpec {
    /// Attitude limit \[rad\]: stop when |φ| or |θ| reaches it. In (0, π/2) (Remark 2);
    /// default 1.5, the spec's.
    pub attitude: f64,
    /// Body-rate limit [rad/s]: stop when |φ̇|, |θ̇| or |ψ̇| exceeds it (over-spin). > 0;
    /// default 100.
    pub rate: f64,
    /// Fly-away distance \[m\]: stop when the tracking error exceeds it. > 0; default 100.
    pub fly_away: f64,
    /// Stop when the commanded U₁ ≤ 0 (Remark 1; default true).
    pub positive_thrust: bool,
    /// Rotor over-spin limit [rad/s]: stop when a commanded rotor speed (inverse mixer)
    /// exceeds it. Absent: not checked. Must be above the hover speed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotor_speed: Option<f64>,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        let l = crate::config::Limits::default();
        Self {
            attitude: l.attitude,
            rate: l.rate,
            fly_away: l.fly_away,
            positive_thrust: l.positive_thrust,
            rotor_speed: l.rotor_speed,
        }
    }
}

/// Integration scheme (spec §4.7).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorSpec {
    /// Fixed-step classical RK4 with step `dt`. Default.
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4), for checking RK4; output still sampled every `dt`.
    Dopri5 {
        /// Relative tolerance \[1\] (default 1e-8).
        #[serde(default = "default_rtol")]
        rtol: f64,
        /// Absolute tolerance [state units] (default 1e-10).
        #[serde(default = "default_atol")]
        atol: f64,
    },
}

/// Default relative tolerance of `dopri5` \[1\].
pub const DEFAULT_RTOL: f64 = 1e-8;
/// Default absolute tolerance of `dopri5` [state units].
pub const DEFAULT_ATOL: f64 = 1e-10;

fn default_rtol() -> f64 {
    DEFAULT_RTOL
}
fn default_atol() -> f64 {
    DEFAULT_ATOL
}

overrides! {
    /// A vehicle: a named parameter set plus optional per-field overrides.
    ///
    /// For `[vehicle]` the base is `set` (default `table1`). For `[controller.model]` the base
    /// is `set` when given, else the resolved true vehicle.
    pub struct VehicleSpec => VehicleParams [
        /// Base parameter set: "table1" (Table 1 as printed) | "plausible_k" (k = 1.4865e-5, Ω_max = 908 rad/s, spec §1.6).
        set: ParamSet,
    ] {
        /// [kg·m²] roll inertia I_x (Table 1: 0.0085136).
        ix: f64,
        /// [kg·m²] pitch inertia I_y (Table 1: 0.0085136).
        iy: f64,
        /// [kg·m²] yaw inertia I_z (Table 1: 0.0085136).
        iz: f64,
        /// [kg] vehicle mass without payload m_o (Table 1: 1.5).
        m_o: f64,
        /// [N/(rad/s)²] thrust coefficient k (Table 1: 1.4865e-7; plausible_k: 1.4865e-5).
        k: f64,
        /// [N·m/(rad/s)²] rotor drag (yaw-torque) coefficient b (Table 1: 1.27513e-7).
        b: f64,
        /// [kg·m²] rotor moment of inertia I_m (Table 1: 8.5e-4).
        i_m: f64,
        /// [m] arm length l (missing from Table 1; 0.225, spec §1.5 gap 1).
        l: f64,
        /// [rad/s] lowest rotor speed Ω_min (spec §1.5 gap 2: 0).
        omega_min: f64,
        /// [rad/s] highest rotor speed Ω_max (spec §1.5 gap 2: 9077; plausible_k: 908).
        omega_max: f64,
        /// [m/s²] gravitational acceleration g (paper: 9.8).
        g: f64,
        /// [m] offset h_g of the weapon's centre of mass from its barrel axis (Table 1: 0.12192).
        h_g: f64,
        /// [kg] bullet mass m_b (Table 1: 0.00635029 = 98 grains).
        m_b: f64,
        /// [kg] gun mass m_g (Table 1: 0.907185 = 2 lb).
        m_g: f64,
        /// [m/s] free-recoil velocity of the gun v_g (Section IV: 1.88976 = 6.2 ft/s).
        v_g: f64,
    }
}

impl VehicleSpec {
    /// The parameters: the named `set` when given, else `base`, with the overrides applied.
    pub fn build(&self, base: VehicleParams) -> VehicleParams {
        let mut p = match self.set {
            Some(set) => VehicleParams::from_set(set),
            None => base,
        };
        self.apply_to(&mut p);
        p
    }
}

/// Plant options.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSpec {
    /// Sign of the roll→y coupling in ÿ (E1): "standard" | "paper". Absent: follows the
    /// controller preset (`Preset::plant_y_accel`: "paper" for `literal`, else "standard").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y_accel: Option<YAccelSign>,
    /// Actuator model (spec §1.7, §6.6): "ideal" (default) | "rotor_limited" (optional
    /// `allocation = "clamp" | "thrust_priority"`, `efficiency = [η₁, η₂, η₃, η₄]`) |
    /// `{ kind = "rotor_dynamics", tau_m = 0.02 }` (first-order motor lag; `tau_m` \[s\] a number
    /// or 4 numbers, plus `allocation` and `efficiency`).
    #[serde(deserialize_with = "tagged")]
    pub actuator: ActuatorModel,
    /// Ω_Φ sign convention (spec §1.5 gap 3): "net_spin_plus_z" (default) | "bouabdallah".
    /// The controller always uses the same convention.
    pub omega_phi_def: OmegaPhiDef,
}

/// Initial plant state (default: at the origin, level, at rest; spec §4.1).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialSpec {
    /// x \[m\].
    pub x: f64,
    /// ẋ [m/s].
    pub vx: f64,
    /// y \[m\].
    pub y: f64,
    /// ẏ [m/s].
    pub vy: f64,
    /// z \[m\] (z up).
    pub z: f64,
    /// ż [m/s].
    pub vz: f64,
    /// Roll φ \[rad\].
    pub phi: f64,
    /// Roll rate φ̇ [rad/s].
    pub phi_dot: f64,
    /// Pitch θ \[rad\].
    pub theta: f64,
    /// Pitch rate θ̇ [rad/s].
    pub theta_dot: f64,
    /// Yaw ψ \[rad\].
    pub psi: f64,
    /// Yaw rate ψ̇ [rad/s].
    pub psi_dot: f64,
}

/// Disturbances acting on the plant.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceSpec {
    /// Eq. (45) sinusoid; absent: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sinusoid: Option<SinusoidSpec>,
    /// Recoil shots (spec §4.3), sorted by `t0`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub recoil: Vec<RecoilSpec>,
    /// User force/torque windows.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub injection: Vec<InjectionSpec>,
    /// Wind and drag ([`super::env`]); absent: still air.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wind: Option<super::env::WindSpec>,
}

/// Eq. (45): ϱᵢ(t) = aᵢ·sin(ω t + phase), added to φ̈, θ̈, ψ̈.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SinusoidSpec {
    /// Amplitudes on roll, pitch, yaw [rad/s²] (paper: 1, 1, 1).
    pub amplitude: [f64; 3],
    /// Angular frequency ω [rad/s] (paper: 8π/25 = 1.0053096491487339).
    pub omega: f64,
    /// Phase \[rad\] (paper: 0).
    pub phase: f64,
}

impl Default for SinusoidSpec {
    fn default() -> Self {
        Self {
            amplitude: [1.0; 3],
            omega: 8.0 * std::f64::consts::PI / 25.0,
            phase: 0.0,
        }
    }
}

/// How one shot's impulse is split between roll and pitch (spec §4.3).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RecoilAxesSpec {
    /// w_φ = w_θ = 1, as printed in (1). Default.
    #[default]
    Both,
    /// One barrel: w_φ = sin(az), w_θ = cos(az).
    SingleGun {
        /// Barrel azimuth \[rad\], from +x_b toward −y_b.
        azimuth: f64,
    },
}

/// One shot: a half-sine angular-deceleration pulse (spec §4.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecoilSpec {
    /// Firing time t_r \[s\] (paper: 0.4).
    pub t0: f64,
    /// Pulse width T_r \[s\] (spec \[A\]: 0.01). Must be > 0.
    pub width: f64,
    /// Severity s_r \[1\] (spec \[C\]: 1 = the physical impulse). Must be ≥ 0.
    pub severity: f64,
    /// Axis weights: "both" (default) | { kind = "single_gun", azimuth = \[rad\] }.
    #[serde(deserialize_with = "tagged")]
    pub axes: RecoilAxesSpec,
    /// Add the translational kick −(J/m)·pulse along the barrel (default false, as the paper).
    pub translational: bool,
}

impl Default for RecoilSpec {
    fn default() -> Self {
        Self {
            t0: 0.4,
            width: 0.01,
            severity: 1.0,
            axes: RecoilAxesSpec::Both,
            translational: false,
        }
    }
}

/// A constant user force/torque over a time window.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InjectionSpec {
    /// Start time \[s\] (default 0).
    pub t_start: f64,
    /// End time \[s\], exclusive; absent: until the end of the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_end: Option<f64>,
    /// Force in the inertial frame \[N\] (default 0).
    pub force: [f64; 3],
    /// Torque about the body axes [N·m] (default 0).
    pub torque: [f64; 3],
}

/// Discrete events.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EventSpec {
    /// Payload mass at t = 0 \[kg\] (default 0).
    pub payload_initial: f64,
    /// Payload changes, strictly increasing in `t`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub payload: Vec<PayloadSpec>,
    /// Fire-control hold \[s\] (>= 0): the flight stack asks the controller to hold its
    /// parameter estimates from each shot's start until this long after the pulse ends.
    /// Absent: no hold (the paper; docs/errata.md N6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fire_hold: Option<f64>,
}

/// From the first step at or after t, ceil(t/dt), on, the payload mass is `mass` (spec §4.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Event time \[s\] (required).
    pub t: f64,
    /// Payload mass from then on \[kg\] (required; 0 = dropped).
    pub mass: f64,
}

/// One scalar reference signal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SignalSpec {
    /// A constant.
    Constant {
        /// The value.
        value: f64,
    },
    /// `offset + amplitude·sin(omega·t + phase)`.
    Sine {
        /// Amplitude (required).
        amplitude: f64,
        /// Angular frequency [rad/s] (required).
        omega: f64,
        /// Phase \[rad\] (default 0).
        #[serde(default)]
        phase: f64,
        /// Offset (default 0).
        #[serde(default)]
        offset: f64,
    },
    /// A sequence of C² quintic moves (spec §4.6); held before the first and after the last.
    Quintic {
        /// The moves, in time order; each starts at or after the end of the previous one,
        /// from the value where it ended.
        steps: Vec<QuinticStepSpec>,
    },
}

impl SignalSpec {
    /// The constant 0.
    pub const ZERO: SignalSpec = SignalSpec::Constant { value: 0.0 };
}

/// One quintic move `from + (to − from)·s((t − t0)/duration)`, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuinticStepSpec {
    /// Value before the move.
    pub from: f64,
    /// Value after the move.
    pub to: f64,
    /// Start time \[s\].
    pub t0: f64,
    /// Duration \[s\] (> 0).
    pub duration: f64,
}

/// Reference trajectories (spec §4.6).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceSpec {
    /// Altitude z_d \[m\] (absent: constant 0). Must be absent when `trajectory` is set.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "opt_tagged"
    )]
    pub z: Option<SignalSpec>,
    /// Roll φ_d \[rad\]; absent: 0. Must be absent when `position` is set.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "opt_tagged"
    )]
    pub phi: Option<SignalSpec>,
    /// Pitch θ_d \[rad\]; absent: 0. Must be absent when `position` is set.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "opt_tagged"
    )]
    pub theta: Option<SignalSpec>,
    /// Yaw ψ_d \[rad\] (absent: constant 0). Must be absent when `trajectory` is set.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "opt_tagged"
    )]
    pub psi: Option<SignalSpec>,
    /// Position references; when set, the position loop (44) supplies φ_d and θ_d (S2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<PositionRefSpec>,
    /// A trajectory ([`crate::trajectory`]): supplies x_d, y_d, z_d and ψ_d, and the position
    /// loop (44) φ_d and θ_d; `z`, `phi`, `theta`, `psi` and `position` must then be absent.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "opt_tagged"
    )]
    pub trajectory: Option<TrajectorySpec>,
}

/// How a trajectory's ψ_d is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum YawSpec {
    /// A constant ψ_d.
    Constant {
        /// ψ_d \[rad\].
        value: f64,
    },
    /// Along the horizontal velocity, unwrapped continuously (not for hover and steps).
    Velocity,
}

impl YawSpec {
    /// The default: constant 0.
    pub const ZERO: YawSpec = YawSpec::Constant { value: 0.0 };
}

impl Default for YawSpec {
    fn default() -> Self {
        Self::ZERO
    }
}

/// One set-point of a `steps` trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// From this time on \[s\] (strictly increasing, the first ≥ 0).
    pub t: f64,
    /// Position [x, y, z] \[m\].
    pub position: [f64; 3],
}

/// A trajectory for the position loop (`[references.trajectory]`, `kind`-tagged; see
/// [`crate::trajectory`] for the formulas). Every kind takes `yaw` (default constant 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectorySpec {
    /// A constant position.
    Hover {
        /// [x, y, z] \[m\] (required).
        position: [f64; 3],
        /// ψ_d (default constant 0).
        #[serde(default, deserialize_with = "tagged")]
        yaw: YawSpec,
    },
    /// Piecewise-constant set-points (derivatives 0); before the first time, the first.
    Steps {
        /// The set-points `[{ t, position }, …]` (required, at least one).
        steps: Vec<StepSpec>,
        /// ψ_d (default constant 0).
        #[serde(default, deserialize_with = "tagged")]
        yaw: YawSpec,
    },
    /// A rest-to-rest quintic move per axis.
    Quintic {
        /// Start [x, y, z] \[m\] (required).
        from: [f64; 3],
        /// End [x, y, z] \[m\] (required).
        to: [f64; 3],
        /// Start time \[s\] (default 0).
        #[serde(default)]
        t0: f64,
        /// Duration \[s\] (required, > 0).
        duration: f64,
        /// ψ_d (default constant 0).
        #[serde(default, deserialize_with = "tagged")]
        yaw: YawSpec,
    },
    /// A horizontal circle centre + R(cos θ, sin θ, 0), θ = phase ± Θ(t).
    Circle {
        /// Centre [x, y, z] \[m\] (required).
        center: [f64; 3],
        /// Radius \[m\] (required, > 0).
        radius: f64,
        /// Period of one turn \[s\] (required, > 0).
        period: f64,
        /// Angle of the start point from the centre \[rad\] (default 0).
        #[serde(default)]
        phase: f64,
        /// Clockwise seen from +z (default false: counter-clockwise).
        #[serde(default)]
        clockwise: bool,
        /// Duration of the smooth ramp-up of the angular rate \[s\] (default 0: none; > 0
        /// starts at rest).
        #[serde(default)]
        ramp: f64,
        /// ψ_d (default constant 0).
        #[serde(default, deserialize_with = "tagged")]
        yaw: YawSpec,
    },
    /// The 1:2 Lissajous figure-eight x = cx + a sin Θ, y = cy + (b/2) sin 2Θ.
    FigureEight {
        /// Centre [x, y, z] \[m\] (required).
        center: [f64; 3],
        /// Half-width along x \[m\] (required, > 0).
        a: f64,
        /// y amplitude parameter b \[m\] (required, > 0; the half-height is b/2).
        b: f64,
        /// Period of one figure \[s\] (required, > 0).
        period: f64,
        /// Ramp duration \[s\] (default 0), as for `circle`.
        #[serde(default)]
        ramp: f64,
        /// ψ_d (default constant 0).
        #[serde(default, deserialize_with = "tagged")]
        yaw: YawSpec,
    },
    /// The minimum-jerk spline through waypoints (rest at both ends).
    MinJerk {
        /// Waypoints `[[x, y, z], …]` \[m\] (required, 2 to 100).
        waypoints: Vec<[f64; 3]>,
        /// Their times \[s\] (required, one per waypoint, strictly increasing, the first ≥ 0).
        times: Vec<f64>,
        /// ψ_d (default constant 0).
        #[serde(default, deserialize_with = "tagged")]
        yaw: YawSpec,
    },
}

/// Position references x_d, y_d \[m\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionRefSpec {
    /// x_d \[m\] (required).
    #[serde(deserialize_with = "tagged")]
    pub x: SignalSpec,
    /// y_d \[m\] (required).
    #[serde(deserialize_with = "tagged")]
    pub y: SignalSpec,
}

/// Which control law flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// PMABC under a preset (including the `abc` baseline). Default.
    #[default]
    Pmabc,
    /// Non-adaptive backstepping with a nominal model.
    Backstepping,
    /// Cascaded PID as in PX4 (gains in `[controller.pid]`).
    Pid,
    /// Geometric tracking on SE(3), Lee et al. 2010 (gains in `[controller.se3]`).
    Se3,
}

impl ControllerKind {
    /// The controllers `--controller` (and Python's `simulate(controller=…)`) selects.
    pub const SELECTABLE: [ControllerKind; 3] = [
        ControllerKind::Pmabc,
        ControllerKind::Pid,
        ControllerKind::Se3,
    ];

    /// Parse a `--controller` value, case-insensitively: `pmabc`, `pid` or `se3`.
    pub fn parse_selectable(s: &str) -> Result<Self, String> {
        Self::SELECTABLE
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown controller `{s}` (allowed: pmabc, pid, se3)"))
    }

    /// The name used in files.
    pub const fn name(self) -> &'static str {
        match self {
            ControllerKind::Pmabc => "pmabc",
            ControllerKind::Backstepping => "backstepping",
            ControllerKind::Pid => "pid",
            ControllerKind::Se3 => "se3",
        }
    }
}

overrides! {
    /// Overrides of the preset's switches (spec §8); every field optional.
    pub struct SwitchOverrides => Switches {
        /// α̇ form (E9): "corrected" | "paper_plus" | "paper_minus" | "paper_mixed".
        #[serde(deserialize_with = "opt_tagged")]
        alpha_dot: AlphaDotForm,
        /// DI term of the attitude update laws (E16): "off" | "paper_literal" | "lyapunov_consistent" | { kind = "e_modification", sigma = [1] }.
        #[serde(deserialize_with = "opt_tagged")]
        di: DiForm,
        /// DI term of the mass update law (E16, E28): "off" | "paper_literal" | "lyapunov_consistent".
        #[serde(deserialize_with = "opt_tagged")]
        mass_di: DiForm,
        /// Sign source of the attitude DI (E17): "oracle" | "nominal" | "estimate".
        #[serde(deserialize_with = "opt_tagged")]
        sign: SignSource,
        /// Sign source of the mass DI (E28): "oracle" | "estimate" | "prediction_error".
        #[serde(deserialize_with = "opt_tagged")]
        mass_sign: SignSource,
        /// Acceleration source of the DI terms: "oracle" | { kind = "dirty_derivative", tau = [s] } | { kind = "levant", lipschitz = [rad/s³, m/s³ for ż] } (Levant's differentiator, spec §6.3).
        #[serde(deserialize_with = "opt_tagged")]
        accel: AccelSource,
        /// Disturbance/recoil estimators (E13): "corrected" | { kind = "paper_pitch_yaw", oracle_sign = bool } | { kind = "paper26", oracle_sign = bool } | { kind = "lumped", gamma_d = [N·m·s/rad] } | "off".
        #[serde(deserialize_with = "opt_tagged")]
        dist: DistEstLaw,
        /// Projection operator (E20): "off" | "paper_literal" | { kind = "standard", weighted = bool } | { kind = "smooth", eps = [1] }.
        #[serde(deserialize_with = "opt_tagged")]
        projection: ProjectionMode,
        /// Convex set of the attitude estimates: { kind = "ball", radius_factor = [1] } | { kind = "box", beta1 = [lo, hi], beta2 = [lo, hi], beta3 = [lo, hi] } (multiples of the model's inertia / I_m).
        #[serde(deserialize_with = "opt_tagged")]
        set: ProjectionSet,
        /// [bool] discrete re-projection after each accepted step (spec §2.4).
        reproject: bool,
        /// Bounds of the mass estimate β̂_z2: "none" | { kind = "interval", lo = [kg], hi = [kg] }.
        #[serde(deserialize_with = "opt_tagged")]
        mass_bounds: MassBounds,
        /// Altitude structure (E27): "paper_split" | "split_outside" | "unified".
        #[serde(deserialize_with = "opt_tagged")]
        alt_structure: AltitudeStructure,
        /// Mass update sign (E25): "corrected" | "paper_literal".
        #[serde(deserialize_with = "opt_tagged")]
        alt_update_sign: AltUpdateSign,
        /// Mass adaptation law (spec §6.2): "gradient" | { kind = "composite", kappa = [1] }.
        #[serde(deserialize_with = "opt_tagged")]
        mass_law: MassLaw,
        /// Pitch gyroscopic sign (E23): "corrected" | "paper".
        #[serde(deserialize_with = "opt_tagged")]
        pitch_gyro: PitchGyroSign,
        /// Position-to-angle inversion (E30): "corrected" | "paper".
        #[serde(deserialize_with = "opt_tagged")]
        pos_to_angle: PositionToAngle,
        /// Ω_Φ evaluation (spec §1.5 gap 4): "from_u1_u4" | { kind = "fixed_point", iters = [1] } | "measured" (rotor speeds, under rotor_dynamics).
        #[serde(deserialize_with = "opt_tagged")]
        omega_phi_eval: OmegaPhiEval,
        /// [bool] freeze all adaptation while the actuators saturate (spec §6.6).
        freeze_on_saturation: bool,
    }
}

overrides! {
    /// Overrides of one attitude channel's gains (Table 2, spec §4.5). For yaw the third
    /// entries of `gamma`, `kd`, `ki` are unused.
    pub struct AttitudeGainOverrides => AttitudeGains {
        /// [1/s] outer (angle) gain c₁.
        c1: f64,
        /// [N·m·s/rad] inner (rate) gain c₂, at torque level (spec §4.5 T2).
        c2: f64,
        /// [Table 2 units] adaptation rates γ₁, γ₂, γ₃ of β̂₁, β̂₂, β̂₃.
        gamma: [f64; 3],
        /// [Table 2 units] disturbance-estimator rate γ_ϱ (Table 2 "γ_θ", E32).
        gamma_rho: f64,
        /// [Table 2 units] recoil-estimator rate γ_χ.
        gamma_chi: f64,
        /// [1] DI acceleration-error weights kd₁, kd₂, kd₃.
        kd: [f64; 3],
        /// [1] DI rate-error weights ki₁, ki₂, ki₃.
        ki: [f64; 3],
    }
}

overrides! {
    /// Overrides of the altitude gains (Table 2 "Z").
    pub struct AltitudeGainOverrides => AltitudeGains {
        /// [1/s] c_z1 (Table 2: 4.9).
        c_z1: f64,
        /// [N·s/m] c_z2 (Table 2: 2).
        c_z2: f64,
        /// [Table 2 units] mass adaptation rate γ_z1 (Table 2: 1.1).
        gamma_z1: f64,
        /// [1] DI acceleration-error weight kd_z1 (Table 2: 4.8).
        kd_z1: f64,
        /// [1] DI rate-error weight ki_z1 (Table 2: 1.1).
        ki_z1: f64,
        /// [s] time constant τ_m of the mass-prediction filters (spec §6.2: 0.05).
        tau_m: f64,
    }
}

overrides! {
    /// Overrides of the position-loop gains (Table 2 X, Y; spec §2.9).
    pub struct PositionGainOverrides => PositionGains {
        /// [1/s] c_x1 (Table 2: 0.48).
        c_x1: f64,
        /// [1/s] c_x2 (Table 2: 5).
        c_x2: f64,
        /// [1/s] c_y1 (Table 2: 0.48).
        c_y1: f64,
        /// [1/s] c_y2 (Table 2: 5).
        c_y2: f64,
        /// [rad] tilt limit θ_max; u_x, u_y are clipped to ±sin(θ_max) (spec [A]: 0.5).
        tilt_max: f64,
        /// [rad/s] command-filter natural frequency ω_n (spec [A]: 50).
        filter_wn: f64,
        /// [1] command-filter damping ratio ζ (spec [A]: 1).
        filter_zeta: f64,
    }
}

overrides! {
    /// Overrides of the PID baseline's gains (`pmabc_core::control::pid`; defaults are PX4's,
    /// scaled to `controller.model`).
    pub struct PidGainOverrides => PidSettings {
        /// [1/s] horizontal position gain (PX4 MPC_XY_P: 0.95).
        pos_p_xy: f64,
        /// [1/s] vertical position gain (PX4 MPC_Z_P: 1).
        pos_p_z: f64,
        /// [1/s] horizontal velocity P gain (PX4 MPC_XY_VEL_P_ACC: 1.8).
        vel_p_xy: f64,
        /// [1/s²] horizontal velocity I gain (PX4 MPC_XY_VEL_I_ACC: 0.4).
        vel_i_xy: f64,
        /// [1/s] vertical velocity P gain (PX4 MPC_Z_VEL_P_ACC: 4).
        vel_p_z: f64,
        /// [1/s²] vertical velocity I gain (PX4 MPC_Z_VEL_I_ACC: 2).
        vel_i_z: f64,
        /// [m/s²] horizontal acceleration limit (PX4 MPC_ACC_HOR_MAX: 5).
        acc_xy_max: f64,
        /// [rad] tilt limit, in (0, π/2) (PX4 MPC_TILTMAX_AIR: 45°).
        tilt_max: f64,
        /// [N] lowest collective thrust (default 0.1·m_o·g).
        thrust_min: f64,
        /// [N] highest collective thrust (default 4kΩ_max² of the model).
        thrust_max: f64,
        /// [1/s] roll/pitch attitude gain (PX4 MC_ROLL_P: 6.5).
        att_p: f64,
        /// [1/s] yaw attitude gain (PX4 MC_YAW_P: 2.8).
        att_p_yaw: f64,
        /// [rad/s] roll/pitch rate set-point limit (PX4 MC_ROLLRATE_MAX: 220°/s).
        rate_max: f64,
        /// [rad/s] yaw rate set-point limit (PX4 MC_YAWRATE_MAX: 200°/s).
        rate_max_yaw: f64,
        /// [1/s] roll/pitch rate P gain (ζ = 1 with att_p: 26).
        rate_p: f64,
        /// [1/s²] roll/pitch rate I gain (PX4 I/P ratio: 34.667).
        rate_i: f64,
        /// [1] roll/pitch rate D gain on the measured rate (PX4 D/P ratio: 0.52).
        rate_d: f64,
        /// [1/s] yaw rate P gain (ζ = 1 with att_p_yaw: 11.2).
        rate_p_yaw: f64,
        /// [1/s²] yaw rate I gain (PX4 I/P ratio: 5.6).
        rate_i_yaw: f64,
        /// [1] yaw rate D gain (PX4 MC_YAWRATE_D: 0).
        rate_d_yaw: f64,
        /// [rad/s²] limit of the rate integral's contribution (PX4 MC_RR_INT_LIM: 0.3 of full torque).
        rate_int_lim: f64,
        /// [s] time constant of the derivative low-pass (PX4 IMU_DGYRO_CUTOFF 30 Hz: 0.0053052).
        tau_d: f64,
    }
}

overrides! {
    /// Overrides of the SE(3) baseline's gains (`pmabc_core::control::se3`; defaults are
    /// Lee 2010's, per unit mass and inertia).
    pub struct Se3GainOverrides => Se3Settings {
        /// [1/s²] position gain per unit mass k_x/m (Lee 2010: 16).
        k_x: f64,
        /// [1/s] velocity gain per unit mass k_v/m (Lee 2010: 5.6).
        k_v: f64,
        /// [1/s²] attitude gain per unit inertia k_R/J (Lee 2010: 8.81/0.082 = 107.44).
        k_r: f64,
        /// [1/s] angular-rate gain per unit inertia k_Ω/J (Lee 2010: 2.54/0.082 = 30.976).
        k_omega: f64,
        /// [rad/s] desired-attitude command-filter natural frequency (spec §2.9: 50).
        filter_wn: f64,
        /// [1] desired-attitude command-filter damping ratio (spec §2.9: 1).
        filter_zeta: f64,
    }
}

/// The controller: a kind, a preset (PMABC only) and optional overrides.
///
/// With `kind = "backstepping"` only the gains that law uses may be given (`c1`, `c2` of the
/// attitude channels, `c_z1`, `c_z2`, the position gains) plus `model`. With `kind = "pid"`
/// or `"se3"` only `[controller.pid]` / `[controller.se3]` and `model` may be given.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// Control law: "pmabc" (default) | "backstepping" | "pid" | "se3".
    pub kind: ControllerKind,
    /// Preset of spec §8 (pmabc only): "literal" | "faithful" | "corrected" (default) | "practical" | "abc".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// Nominal prior scale β_nom = prior_scale·β_model \[1\] (pmabc only; preset value).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_scale: Option<f64>,
    /// Upper payload bound m_p,max of the mass bounds \[kg\] (pmabc only; preset value 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub m_p_max: Option<f64>,
    /// Definition of Q (E5, pmabc only): "eq3" (default) | "text_with_ix".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q_def: Option<QDef>,
    /// Switch overrides (pmabc only).
    #[serde(skip_serializing_if = "SwitchOverrides::is_empty")]
    pub switches: SwitchOverrides,
    /// Roll gain overrides.
    #[serde(skip_serializing_if = "AttitudeGainOverrides::is_empty")]
    pub roll: AttitudeGainOverrides,
    /// Pitch gain overrides.
    #[serde(skip_serializing_if = "AttitudeGainOverrides::is_empty")]
    pub pitch: AttitudeGainOverrides,
    /// Yaw gain overrides.
    #[serde(skip_serializing_if = "AttitudeGainOverrides::is_empty")]
    pub yaw: AttitudeGainOverrides,
    /// Altitude gain overrides.
    #[serde(skip_serializing_if = "AltitudeGainOverrides::is_empty")]
    pub altitude: AltitudeGainOverrides,
    /// Position gain overrides.
    #[serde(skip_serializing_if = "PositionGainOverrides::is_empty")]
    pub position: PositionGainOverrides,
    /// PID gain overrides (`kind = "pid"` only).
    #[serde(skip_serializing_if = "PidGainOverrides::is_empty")]
    pub pid: PidGainOverrides,
    /// SE(3) gain overrides (`kind = "se3"` only).
    #[serde(skip_serializing_if = "Se3GainOverrides::is_empty")]
    pub se3: Se3GainOverrides,
    /// The controller's nominal model of the vehicle; absent fields: the true vehicle.
    #[serde(skip_serializing_if = "VehicleSpec::is_empty")]
    pub model: VehicleSpec,
}
