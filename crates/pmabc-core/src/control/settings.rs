//! Settings of the PMABC controller: gains (Table 2 mapped as in spec §4.5) and the switches
//! that select printed or corrected forms (spec §8). Every field has its unit and the paper's
//! symbol in its doc line; defaults are the `Corrected` preset.

use crate::model::{OmegaPhiDef, OmegaPhiEval, QDef, VehicleParams};

macro_rules! serde_enum {
    ($(#[$m:meta])* $v:vis enum $name:ident { $($body:tt)* }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields))]
        $v enum $name { $($body)* }
    };
}

serde_enum! {
    /// Form of the virtual-control derivative α̇ (spec §2.1, erratum E9).
    pub enum AlphaDotForm {
        /// α̇ = −c₁(ẋ − ẋ_d) + ẍ_d, the exact derivative of α = −c₁(x − x_d) + ẋ_d. Default.
        Corrected,
        /// (−c₁ + ẍ_d)(ẋ − ẋ_d) everywhere.
        PaperPlus,
        /// (−c₁ − ẍ_d)(ẋ − ẋ_d) everywhere.
        PaperMinus,
        /// PaperPlus in update laws, PaperMinus in the attitude control laws, exactly as printed.
        PaperMixed,
    }
}

serde_enum! {
    /// The derivative-integral (DI) robustifying term of the update laws (spec §2.3, E16).
    pub enum DiForm {
        /// No DI term: β̂̇ = γτ (ABC).
        Off,
        /// As printed in (29)/(42): β̂̇ⱼ = γⱼ z_r [Y′ⱼ − SⱼDⱼ] (sign flipped for j = 3 and
        /// for the mass law, as printed).
        PaperLiteral,
        /// β̂̇ⱼ = γⱼ(τⱼ + SⱼDⱼ): the law that gives the paper's own inequality (30). Default.
        LyapunovConsistent,
        /// β̂̇ⱼ = γⱼ(τⱼ − σDⱼ(β̂ⱼ − β_nom,ⱼ)), e-modification weighted by the DI magnitude.
        EModification {
            /// Leakage gain σ \[1\].
            sigma: f64,
        },
    }
}

serde_enum! {
    /// Where the sign Sⱼ of the DI term comes from (spec §2.3, E17).
    pub enum SignSource {
        /// sgn(βⱼ − β̂ⱼ) from the true parameters: simulation only.
        Oracle,
        /// sgn(β_nom,ⱼ − β̂ⱼ) from the controller's nominal prior (spec §6.1).
        Nominal,
        /// sgn(β̂ⱼ), as printed for the altitude law (42).
        Estimate,
        /// sgn(−ε) from the filtered mass prediction error (spec §6.2); mass only.
        PredictionError,
    }
}

serde_enum! {
    /// Where the accelerations in the DI term come from (spec §2.3, §6.3).
    pub enum AccelSource {
        /// The plant's own φ̈, θ̈, ψ̈, z̈ in the same right-hand-side call: simulation only.
        Oracle,
        /// Dirty derivative s/(τs + 1) of the measured rates.
        DirtyDerivative {
            /// Filter time constant τ_f \[s\] (spec: 5 ms).
            tau: f64,
        },
        /// Levant's robust exact differentiator of the measured rates (spec §6.3; the
        /// equations and the choice of L in [`crate::control::differentiator`]).
        Levant {
            /// L, a bound on |f̈| of every differentiated rate, φ̇, θ̇, ψ̇ in rad/s³ and ż in
            /// m/s³ (> 0; no default: it is the differentiator's one tuning knob).
            lipschitz: f64,
        },
    }
}

serde_enum! {
    /// Disturbance and recoil estimators, eq. (26) (spec §2.2, E13; §6.5).
    pub enum DistEstLaw {
        /// ϱ̂̇ = (γ_ϱ/2)z_r, χ̂̇ = −(γ_χ/2)Qz_r. Default.
        Corrected,
        /// ϱ̂̇ = (γ_ϱ/2)Sz_r, χ̂̇ = +(γ_χ/2)SQz_r as printed for pitch and yaw.
        PaperPitchYaw {
            /// S = sgn(β₁ − β̂₁) from the truth when true, else +1.
            oracle_sign: bool,
        },
        /// ϱ̂̇ = −(γ_ϱ/2)Sz_r, χ̂̇ = −(γ_χ/2)SQz_r, the tilde form of (26).
        Paper26 {
            /// S = sgn(β₁ − β̂₁) from the truth when true, else +1.
            oracle_sign: bool,
        },
        /// Estimate d̂ = β₁(ϱ − Qχ) directly: U ⊃ −d̂, d̂̇ = γ_d z_r (spec §6.5).
        Lumped {
            /// Integral gain γ_d [N·m·s/rad].
            gamma_d: f64,
        },
        /// ϱ̂ = χ̂ = 0.
        Off,
    }
}

serde_enum! {
    /// The projection modification (32) (spec §2.4, E20; §6.4).
    pub enum ProjectionMode {
        /// No projection (ABC).
        Off,
        /// As printed: active whenever β̂ᵀ∇f > 0, i.e. almost always; degenerate.
        PaperLiteral,
        /// Active when f(β̂) ≥ 0 and ∇fᵀβ̂̇ > 0. Default (unweighted).
        Standard {
            /// Γ-weighted (Krstić–Kanellakopoulos–Kokotović Lemma E.1) instead of unweighted.
            weighted: bool,
        },
        /// Lavretsky–Gibson smooth operator (spec §6.4).
        Smooth {
            /// Boundary-layer parameter ε \[1\] (spec: 0.1).
            eps: f64,
        },
    }
}

serde_enum! {
    /// The convex set of the attitude estimates (spec §2.4).
    pub enum ProjectionSet {
        /// Ball ‖β̂‖ ≤ β_M with β_M = `radius_factor`·‖β_model‖ \[A\]: 1.5.
        Ball {
            /// ρ_M \[1\].
            radius_factor: f64,
        },
        /// Component-wise box: β₁ ∈ beta1·I, β₂ ∈ beta2·I, β₃ ∈ beta3·I_m (spec §2.4).
        Box {
            /// Bounds of β₁ as multiples of the axis inertia \[1\] (spec: [0.5, 2]).
            beta1: [f64; 2],
            /// Bounds of β₂ as multiples of the axis inertia \[1\] (spec: [−1, 1]).
            beta2: [f64; 2],
            /// Bounds of β₃ as multiples of I_m \[1\] (spec: [0, 5]).
            beta3: [f64; 2],
        },
    }
}

serde_enum! {
    /// Structure of the altitude law (spec §2.8, E27).
    pub enum AltitudeStructure {
        /// U₁ = U_o + U_p with c_z2 inside β̂_z2 in U_p, as printed. Default.
        PaperSplit,
        /// U₁ = U_o + U_p with c_z2 outside in both parts.
        SplitOutside,
        /// U₁ = [−z₇ − c_z2 z₈ + (m_o + m̂_p)(g + α̇₄)]/Δ_z, estimating m̂_p.
        Unified,
    }
}

serde_enum! {
    /// Sign of the mass update law (spec §2.8 Z1, E25).
    pub enum AltUpdateSign {
        /// β̂̇_z2 = −γ z₈(g + α̇₄) + DI (read β̃̇ as β̂̇). Default.
        Corrected,
        /// β̂̇_z2 = +γ z₈(g + α̇₄) + …: (42) taken literally as a β̃̇ law; diverges.
        PaperLiteral,
    }
}

serde_enum! {
    /// The mass adaptation law (spec §6.2).
    pub enum MassLaw {
        /// Lyapunov gradient law (42) (plus DI per `mass_di`). Default.
        Gradient,
        /// Composite adaptation (Slotine & Li 1989): adds −κφ_f ε to the gradient law.
        Composite {
            /// Prediction-error weight κ \[1\] (spec: 1).
            kappa: f64,
        },
    }
}

serde_enum! {
    /// Sign of the pitch gyroscopic regressor (spec §2.6 P1, E23).
    pub enum PitchGyroSign {
        /// U₃ ⊃ −β̂_θ3Ω_Φx₈, β̂̇_θ3 = +γz₄Ω_Φx₈, truth +I_m. Default.
        Corrected,
        /// As printed (copied from roll): U₃ ⊃ +β̂_θ3Ω_Φx₈; truth −I_m.
        Paper,
    }
}

serde_enum! {
    /// Position-to-angle inversion of (44) (spec §2.9, E30/E31).
    pub enum PositionToAngle {
        /// φ_c = asin(u_xS_ψ − u_yC_ψ), θ_c = asin((u_xC_ψ + u_yS_ψ)/C_φc). Default.
        Corrected,
        /// θ_c = asin(u_x), φ_c = asin(u_y), matching the printed ÿ sign (`YAccelSign::Paper`).
        Paper,
    }
}

serde_enum! {
    /// Bounds of the mass estimate β̂_z2 (spec §2.4 "mass parameter").
    pub enum MassBounds {
        /// No bounds (ABC).
        None,
        /// β̂_z2 ∈ [lo, hi] \[kg\].
        Interval {
            /// Lower bound \[kg\] (spec: 0).
            lo: f64,
            /// Upper bound \[kg\] (spec: m_p,max = 2).
            hi: f64,
        },
    }
}

/// Gains of one attitude channel (Table 2, spec §4.5). For yaw the third entries are unused.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AttitudeGains {
    /// c₁: outer (angle) gain [1/s].
    pub c1: f64,
    /// c₂: inner (rate) gain at torque level [N·m·s/rad] (spec §4.5 T2).
    pub c2: f64,
    /// γ₁, γ₂, γ₃: adaptation rates of β̂₁, β̂₂, β̂₃ [Table 2 units].
    pub gamma: [f64; 3],
    /// γ_ϱ: disturbance-estimator rate (Table 2 "γ_θ", E32).
    pub gamma_rho: f64,
    /// γ_χ: recoil-estimator rate.
    pub gamma_chi: f64,
    /// kd₁, kd₂, kd₃: DI acceleration-error weights.
    pub kd: [f64; 3],
    /// ki₁, ki₂, ki₃: DI rate-error weights.
    pub ki: [f64; 3],
}

impl AttitudeGains {
    /// Table 2, roll column.
    pub const ROLL: Self = Self {
        c1: 20.0,
        c2: 4.776,
        gamma: [0.28, 4.98, 1.03],
        gamma_rho: 10.0,
        gamma_chi: 1.32,
        kd: [0.045, 0.45, 0.35],
        ki: [0.1, 0.01, 0.01],
    };
    /// Table 2, pitch column (ki_θ1 = 1e-5 kept as printed, spec §4.5 T5).
    pub const PITCH: Self = Self {
        c1: 20.0,
        c2: 5.98,
        gamma: [1.98, 4.82, 1.03],
        gamma_rho: 1.2,
        gamma_chi: 1.32,
        kd: [0.21, 0.41, 0.35],
        ki: [0.00001, 0.001, 0.01],
    };
    /// Table 2, yaw column (no χ, no third parameter).
    pub const YAW: Self = Self {
        c1: 20.0,
        c2: 2.8,
        gamma: [12.98, 0.28, 0.0],
        gamma_rho: 10.0,
        gamma_chi: 0.0,
        kd: [0.2, 0.99, 0.0],
        ki: [0.1, 0.5, 0.0],
    };
}

/// Gains of the altitude loop (Table 2 "Z", spec §4.5).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct AltitudeGains {
    /// c_z1 [1/s] (Table 2: 4.9).
    pub c_z1: f64,
    /// c_z2 [N·s/m] (Table 2: 2).
    pub c_z2: f64,
    /// γ_z1: mass adaptation rate (Table 2: 1.1).
    pub gamma_z1: f64,
    /// kd_z1: DI acceleration-error weight (Table 2: 4.8; E29 index typo).
    pub kd_z1: f64,
    /// ki_z1: DI rate-error weight (Table 2: 1.1).
    pub ki_z1: f64,
    /// τ_m: time constant of the mass-prediction filters \[s\] (spec §6.2: 0.05).
    pub tau_m: f64,
}

impl Default for AltitudeGains {
    fn default() -> Self {
        Self {
            c_z1: 4.9,
            c_z2: 2.0,
            gamma_z1: 1.1,
            kd_z1: 4.8,
            ki_z1: 1.1,
            tau_m: 0.05,
        }
    }
}

/// Gains of the position loop (44) and its command filter (spec §2.9).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct PositionGains {
    /// c_x1 [1/s] (Table 2: 0.48).
    pub c_x1: f64,
    /// c_x2 (Table 2: 5).
    pub c_x2: f64,
    /// c_y1 [1/s] (Table 2: 0.48).
    pub c_y1: f64,
    /// c_y2 (Table 2: 5).
    pub c_y2: f64,
    /// Tilt limit θ_max \[rad\]; u_x, u_y are clipped to ±sin(θ_max) \[A\]: 0.5.
    pub tilt_max: f64,
    /// Command-filter natural frequency ω_n [rad/s] \[A\]: 50.
    pub filter_wn: f64,
    /// Command-filter damping ratio ζ \[1\] \[A\]: 1.
    pub filter_zeta: f64,
}

impl Default for PositionGains {
    fn default() -> Self {
        Self {
            c_x1: 0.48,
            c_x2: 5.0,
            c_y1: 0.48,
            c_y2: 5.0,
            tilt_max: 0.5,
            filter_wn: 50.0,
            filter_zeta: 1.0,
        }
    }
}

/// The switches of spec §8.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Switches {
    /// α̇ form (E9).
    pub alpha_dot: AlphaDotForm,
    /// DI term of the attitude update laws (E16).
    pub di: DiForm,
    /// DI term of the mass update law (E16, E28).
    pub mass_di: DiForm,
    /// Sign source of the attitude DI (E17).
    pub sign: SignSource,
    /// Sign source of the mass DI (E28).
    pub mass_sign: SignSource,
    /// Acceleration source of the DI terms.
    pub accel: AccelSource,
    /// Disturbance and recoil estimators (E13).
    pub dist: DistEstLaw,
    /// Projection operator (E20).
    pub projection: ProjectionMode,
    /// Convex set of the attitude estimates.
    pub set: ProjectionSet,
    /// Discrete re-projection after each accepted step (spec §2.4).
    pub reproject: bool,
    /// Bounds of the mass estimate.
    pub mass_bounds: MassBounds,
    /// Altitude structure (E27).
    pub alt_structure: AltitudeStructure,
    /// Mass update sign (E25).
    pub alt_update_sign: AltUpdateSign,
    /// Mass adaptation law.
    pub mass_law: MassLaw,
    /// Pitch gyroscopic sign (E23).
    pub pitch_gyro: PitchGyroSign,
    /// Position-to-angle inversion (E30).
    pub pos_to_angle: PositionToAngle,
    /// How Ω_Φ is evaluated (spec §1.5 gap 4).
    pub omega_phi_eval: OmegaPhiEval,
    /// Freeze all adaptation while the actuators saturate (spec §6.6).
    pub freeze_on_saturation: bool,
}

/// Everything the PMABC controller needs besides its state.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PmabcSettings {
    /// Roll gains (Table 2 φ).
    pub roll: AttitudeGains,
    /// Pitch gains (Table 2 θ).
    pub pitch: AttitudeGains,
    /// Yaw gains (Table 2 ψ).
    pub yaw: AttitudeGains,
    /// Altitude gains (Table 2 Z).
    pub altitude: AltitudeGains,
    /// Position-loop gains (Table 2 X, Y).
    pub position: PositionGains,
    /// Printed-or-corrected switches (spec §8).
    pub switches: Switches,
    /// The controller's model of the vehicle: m_o, g, k, b, l, Ω_max (for Ω_Φ), the inertias
    /// and I_m (for the projection radii, boxes and nominal priors), h_g, m_b, m_g (for Q).
    pub model: VehicleParams,
    /// Definition of Q (E5).
    pub q_def: QDef,
    /// Sign convention of Ω_Φ; must match the plant's (spec §1.5 gap 3).
    pub omega_phi_def: OmegaPhiDef,
    /// Nominal prior β_nom = `prior_scale`·β_model for `SignSource::Nominal` and
    /// e-modification \[1\] (spec §6.1; 0.95 in the practical preset).
    pub prior_scale: f64,
    /// Upper bound m_p,max of the payload \[kg\] \[A\]: 2. The interval against which spec §5 M8
    /// reports an *unbounded* mass estimate (ABC); a projected estimate uses
    /// `switches.mass_bounds`, which the presets set to [0, 2].
    pub m_p_max: f64,
}

/// A setting outside its allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettingsError {
    /// Dotted path of the offending field, for example `"roll.c1"`.
    pub field: &'static str,
    /// The value given (NaN when the problem is a combination of switches).
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

impl core::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.value.is_nan() {
            write!(f, "{}: {}", self.field, self.allowed)
        } else {
            write!(
                f,
                "{} = {} is not allowed (must be {})",
                self.field, self.value, self.allowed
            )
        }
    }
}

/// `v` finite and > 0, else an error naming `field` (shared by every law's `validate`).
pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SettingsError {
            field,
            value: v,
            allowed: "finite and > 0",
        })
    }
}

/// `v` finite and >= 0, else an error naming `field`.
pub(crate) fn nonneg(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SettingsError {
            field,
            value: v,
            allowed: "finite and >= 0",
        })
    }
}

/// A tilt limit in (0, π/2) rad (Remark 2: the model holds only below π/2).
pub(crate) fn tilt(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 && v < core::f64::consts::FRAC_PI_2 {
        Ok(())
    } else {
        Err(SettingsError {
            field,
            value: v,
            allowed: "in (0, pi/2) rad",
        })
    }
}

fn combo(field: &'static str, allowed: &'static str) -> SettingsError {
    SettingsError {
        field,
        value: f64::NAN,
        allowed,
    }
}

impl AttitudeGains {
    fn validate(&self, names: &[&'static str; 15], n: usize) -> Result<(), SettingsError> {
        positive(names[0], self.c1)?;
        positive(names[1], self.c2)?;
        for j in 0..n {
            nonneg(names[2 + j], self.gamma[j])?;
            nonneg(names[5 + j], self.kd[j])?;
            nonneg(names[8 + j], self.ki[j])?;
        }
        nonneg(names[11], self.gamma_rho)?;
        nonneg(names[12], self.gamma_chi)?;
        Ok(())
    }
}

macro_rules! gain_names {
    ($ch:literal) => {
        [
            concat!($ch, ".c1"),
            concat!($ch, ".c2"),
            concat!($ch, ".gamma[0]"),
            concat!($ch, ".gamma[1]"),
            concat!($ch, ".gamma[2]"),
            concat!($ch, ".kd[0]"),
            concat!($ch, ".kd[1]"),
            concat!($ch, ".kd[2]"),
            concat!($ch, ".ki[0]"),
            concat!($ch, ".ki[1]"),
            concat!($ch, ".ki[2]"),
            concat!($ch, ".gamma_rho"),
            concat!($ch, ".gamma_chi"),
            "",
            "",
        ]
    };
}

impl PmabcSettings {
    /// Check every gain and every combination of switches. Gains the paper requires positive
    /// (c₁, c₂, c_z1, c_z2, c_x·, c_y·) must be > 0; rates and DI weights ≥ 0.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.roll.validate(&gain_names!("roll"), 3)?;
        self.pitch.validate(&gain_names!("pitch"), 3)?;
        self.yaw.validate(&gain_names!("yaw"), 2)?;
        let a = &self.altitude;
        positive("altitude.c_z1", a.c_z1)?;
        positive("altitude.c_z2", a.c_z2)?;
        nonneg("altitude.gamma_z1", a.gamma_z1)?;
        nonneg("altitude.kd_z1", a.kd_z1)?;
        nonneg("altitude.ki_z1", a.ki_z1)?;
        positive("altitude.tau_m", a.tau_m)?;
        let p = &self.position;
        positive("position.c_x1", p.c_x1)?;
        positive("position.c_x2", p.c_x2)?;
        positive("position.c_y1", p.c_y1)?;
        positive("position.c_y2", p.c_y2)?;
        tilt("position.tilt_max", p.tilt_max)?;
        positive("position.filter_wn", p.filter_wn)?;
        positive("position.filter_zeta", p.filter_zeta)?;
        if let Err(e) = self.model.validate() {
            return Err(SettingsError {
                field: "model",
                value: e.value,
                allowed: "a valid vehicle (see its own error)",
            });
        }
        positive("prior_scale", self.prior_scale)?;
        positive("m_p_max", self.m_p_max)?;
        let s = &self.switches;
        if let DiForm::EModification { sigma } = s.di {
            nonneg("switches.di.sigma", sigma)?;
        }
        if let DiForm::EModification { .. } = s.mass_di {
            return Err(combo("switches.mass_di", "e_modification is not available for the mass law (its nominal 0 is wrong, spec §2.3)"));
        }
        if s.sign == SignSource::PredictionError {
            return Err(combo(
                "switches.sign",
                "prediction_error is a mass-only sign source; use oracle, nominal or estimate",
            ));
        }
        if s.mass_sign == SignSource::Nominal {
            return Err(combo("switches.mass_sign", "nominal has no meaning for the payload mass; use oracle, estimate or prediction_error"));
        }
        if let AccelSource::DirtyDerivative { tau } = s.accel {
            positive("switches.accel.tau", tau)?;
        }
        if let AccelSource::Levant { lipschitz } = s.accel {
            positive("switches.accel.lipschitz", lipschitz)?;
        }
        if let DistEstLaw::Lumped { gamma_d } = s.dist {
            nonneg("switches.dist.gamma_d", gamma_d)?;
        }
        if let ProjectionMode::Smooth { eps } = s.projection {
            positive("switches.projection.eps", eps)?;
        }
        match s.set {
            ProjectionSet::Ball { radius_factor } => {
                positive("switches.set.radius_factor", radius_factor)?
            }
            ProjectionSet::Box {
                beta1,
                beta2,
                beta3,
            } => {
                for (f, b) in [
                    ("switches.set.beta1", beta1),
                    ("switches.set.beta2", beta2),
                    ("switches.set.beta3", beta3),
                ] {
                    if !(b[0].is_finite() && b[1].is_finite() && b[0] < b[1]) {
                        return Err(SettingsError {
                            field: f,
                            value: b[0],
                            allowed: "[lo, hi] with finite lo < hi",
                        });
                    }
                }
            }
        }
        if let MassBounds::Interval { lo, hi } = s.mass_bounds {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(SettingsError {
                    field: "switches.mass_bounds",
                    value: lo,
                    allowed: "lo < hi, both finite",
                });
            }
        }
        if let MassLaw::Composite { kappa } = s.mass_law {
            nonneg("switches.mass_law.kappa", kappa)?;
        }
        if let OmegaPhiEval::FixedPoint { iters } = s.omega_phi_eval {
            if iters == 0 || iters > 100 {
                return Err(SettingsError {
                    field: "switches.omega_phi_eval.iters",
                    value: iters as f64,
                    allowed: "in 1..=100",
                });
            }
        }
        Ok(())
    }

    /// True when the settings read the simulator's truth (an oracle sign or acceleration, or
    /// an oracle sign inside the disturbance estimators). Such settings cannot fly.
    pub fn requires_truth(&self) -> bool {
        let s = &self.switches;
        // The DI magnitude Dⱼ needs accelerations in every DI form; the sign Sⱼ only in the
        // paper's and the Lyapunov-consistent forms (e-modification uses β̂ − β_nom).
        let di_accel = !matches!(s.di, DiForm::Off);
        let di_sign = matches!(s.di, DiForm::PaperLiteral | DiForm::LyapunovConsistent);
        let mass_di_on = !matches!(s.mass_di, DiForm::Off);
        (di_sign && s.sign == SignSource::Oracle)
            || (mass_di_on && s.mass_sign == SignSource::Oracle)
            || ((di_accel || mass_di_on) && matches!(s.accel, AccelSource::Oracle))
            || matches!(
                s.dist,
                DistEstLaw::PaperPitchYaw { oracle_sign: true }
                    | DistEstLaw::Paper26 { oracle_sign: true }
            )
    }
}
