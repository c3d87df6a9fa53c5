//! Cascaded PID baseline, structured as the PX4 multicopter controllers (PX4 user guide,
//! "Controller Diagrams": multicopter position controller and multicopter attitude/rate
//! controllers; the source files `PositionControl.cpp`, `ControlMath.cpp`, `AttitudeControl`,
//! `RateControl.cpp`).
//!
//! The cascade, outermost first (every loop in physical units, so the gains carry over to any
//! vehicle through its mass m_o and inertias I_x, I_y, I_z):
//!
//! 1. **Position P**: v_sp = K_p·(p_d − p) + ṗ_d (velocity feed-forward, as PX4's trajectory
//!    set-points).
//! 2. **Velocity PID** (P and I; PX4's D defaults to 0 on z and is left out on x, y, see
//!    below): a_sp = K_v·e_v + K_i·∫e_v + p̈_d, e_v = v_sp − v. Anti-windup as PX4's
//!    `_velocityControl`: vertically, *clamping* (the integrator stops when the vertical thrust
//!    is saturated and the error pushes further into the saturation) and the integral
//!    contribution limited to ±g; horizontally, PX4's *tracking* anti-windup
//!    e_v,lim = e_v − (a_xy − a_xy,sat)·(2/K_v), where a_xy,sat is the acceleration the
//!    limited horizontal force of step 3 produces (after `acc_xy_max`, the tilt limit and the
//!    thrust left: PX4's `acc_sp_xy_produced`), and the contribution limited to the horizontal
//!    acceleration limit.
//!
//!    Both limits bound the integrator *state* (as `rate_int_lim` does in step 5), as PX4's
//!    `_velocityControl` constrains its vertical integrator state `_vel_int(2)` to ±g before
//!    every use (PX4's state includes the gain K_i, so limiting it limits the contribution,
//!    and the integral unwinds as soon as the error reverses): ∫e_v stops at ±L,
//!    L = `acc_xy_max`/K_i,xy on x, y and g/K_i,z on z (its rate, after the anti-windup above,
//!    is 0 while it is at or beyond ±L and points outwards), and is clamped into [−L, L] after
//!    every integration step. The contribution is K_i times the state as it is, so it is
//!    within ±`acc_xy_max` (±g) at every step, and at an integrator's intermediate stages
//!    beyond it by at most a chord. With K_i = 0 the integrator is held at 0.
//! 3. **Acceleration → thrust and attitude** (`_accelerationControl`, `thrustToAttitude`):
//!    the horizontal acceleration is limited to `acc_xy_max`; the *vertical thrust first*:
//!    F_z = m_o(g + a_z) is saturated to [`thrust_min`, `thrust_max`]; then the horizontal
//!    force m_o·a_xy is limited by the tilt limit (|F_xy| ≤ F_z·tan θ_max) and by the thrust
//!    left (|F_xy| ≤ √(F_max² − F_z²)). U₁ = |F| and the attitude set-point is the ZYX
//!    attitude whose thrust axis is F/|F| at the measured heading ψ: with
//!    d = F/|F|, d₁ = d_xC_ψ + d_yS_ψ = S_θC_φ, d₂ = d_xS_ψ − d_yC_ψ = S_φ, d₃ = C_θC_φ
//!    (from [`thrust_direction`](crate::model::plant::thrust_direction), standard ÿ sign),
//!    φ_sp = asin d₂, θ_sp = atan2(d₁, d₃).
//! 4. **Attitude P** per axis: ω_sp = K_att·(η_sp − η) + η̇_d (yaw error wrapped to (−π, π]),
//!    limited to ±`rate_max` (PX4 MC_ROLLRATE_MAX). The paper's plant (eq. (1)/(3)) is the
//!    near-hover model whose rotational states are the Euler angles and their rates, so the
//!    per-axis Euler error *is* the attitude error of this plant (PX4 uses the quaternion
//!    error for the full rigid body).
//! 5. **Rate PID** per axis: U = I·(K_ω·e_ω + K_ωi·∫e_ω − K_ωd·ω̇_f), with e_ω = ω_sp − ω, the
//!    integral limited (PX4 MC_RR_INT_LIM) and scaled by PX4's i-factor
//!    1 − (e_ω/400°/s)², frozen while the actuators saturate, and the derivative taken of the
//!    *measured* rate through a first-order low-pass (no derivative kick on set-point steps;
//!    PX4 IMU_DGYRO_CUTOFF): ω̇_f = (ω − w)/τ_d, ẇ = ω̇_f.
//!
//! **Without position references** (`Reference::xy = None`, the attitude scenarios S0/S1), step
//! 1-3 run for z only, the attitude set-points are the references φ_d, θ_d, ψ_d (with their
//! rates as feed-forward), and U₁ = F_z/(C_θC_φ) (tilt compensation, Δ_z guarded as in the
//! altitude loop), saturated to `thrust_max`.
//!
//! Ω_Φ is evaluated from (U₁, U₄) by the controller's mixer exactly as PMABC does
//! (`OmegaPhiEval::FromU1U4`, spec §1.5 gap 4), so the plant and the controller agree.
//!
//! # Gains and where they come from
//!
//! The position and velocity gains are PX4's defaults, which are already in physical units
//! (m/s per m, m/s² per m/s): MPC_XY_P = 0.95, MPC_XY_VEL_P_ACC = 1.8, MPC_XY_VEL_I_ACC = 0.4,
//! MPC_Z_P = 1, MPC_Z_VEL_P_ACC = 4, MPC_Z_VEL_I_ACC = 2, MPC_ACC_HOR_MAX = 5,
//! MPC_TILTMAX_AIR = 45°. The closed position loop is then s² + K_v s + K_vK_p (ζ = 0.69 on
//! x/y, ζ = 1 on z). The attitude P gains are PX4's MC_ROLL_P = MC_PITCH_P = 6.5,
//! MC_YAW_P = 2.8 [1/s]. PX4's rate gains are normalised (torque fraction per rad/s) and do
//! not transfer; the rate P gain is placed instead: with U = I·K_ω·e_ω the axis is
//! η̈ = K_ω(K_att(η_sp − η) − η̇), s² + K_ωs + K_ωK_att, critically damped for
//! K_ω = 4K_att: 26 [1/s] on roll/pitch, 11.2 [1/s] on yaw. The I and D gains keep PX4's
//! ratios to P: MC_ROLLRATE_I/P = 0.2/0.15 = 4/3 [1/s], MC_ROLLRATE_D/P = 0.003/0.15 = 0.02 \[s\],
//! MC_YAWRATE_I/P = 0.1/0.2 = 1/2 [1/s], MC_YAWRATE_D = 0. The integral limit keeps PX4's
//! MC_RR_INT_LIM = 0.3 of the full torque: 0.3·l·k·Ω_max²/I [rad/s²]. The derivative cut-off
//! is PX4's IMU_DGYRO_CUTOFF = 30 Hz, τ_d = 1/(2π·30) s. The thrust range is [0.1·m_o·g,
//! 4kΩ_max²] (all four rotors at Ω_max; PX4 MPC_THR_MIN = 0.12 of full thrust keeps the
//! rotors spinning, here a tenth of hover thrust keeps U₁ > 0, Remark 1).
//!
//! # Where it departs from PX4 (deliberately)
//!
//! * **No hover-thrust estimator.** PX4 estimates the hover thrust (`MPC_USE_HTE = 1`); here
//!   the thrust feed-forward is the nominal m_o·g, and a payload is found only by the velocity
//!   integrator. So S6's 1 kg pick-up sags ≈ 1 m, as PX4 would with `MPC_USE_HTE = 0`.
//! * **Horizontal acceleration clipped** at MPC_ACC_HOR_MAX = 5 m/s² inside the controller (in
//!   PX4 it bounds the trajectory generator, and the controller saturates thrust and tilt).
//! * **No velocity D term** (PX4's MPC_XY_VEL_D_ACC = 0.2 is left out: it needs a filtered
//!   acceleration, which the plant state does not hold).
//! * **Horizontal velocity integrators limited** to ±`acc_xy_max`/K_i,xy (PX4 limits only the
//!   vertical one and relies on the tracking anti-windup horizontally).
//! * The rate integrators freeze on any torque saturation rather than per direction, and the
//!   yaw integral limit uses the roll/pitch torque scale; there are no velocity set-point limits.
//!
//! # Controller state (`CtrlState` slots owned by this law)
//!
//! | Slot | Symbol | Unit |
//! |---|---|---|
//! | [`VEL_INT`]`..+3` | ∫e_v for x, y, z | m |
//! | [`RATE_INT`]`..+3` | ∫e_ω for φ̇, θ̇, ψ̇ | rad |
//! | [`RATE_FILT`]`..+3` | low-pass states w of φ̇, θ̇, ψ̇ | rad/s |
//!
//! The other slots stay 0.
//!
//! ```
//! use pmabc_core::control::{Discrete, Measurement, Pid, PidSettings, Ref3, Reference};
//! use pmabc_core::model::VehicleParams;
//! let p = VehicleParams::table1();
//! let mut ctl = Discrete::new(Pid::for_flight(PidSettings::with_model(p)).unwrap());
//! let mut meas = Measurement::default();
//! meas.x[4] = 1.0; // hovering at z = 1 m, on the position reference
//! let r = Reference {
//!     z: Ref3::hold(1.0),
//!     xy: Some([Ref3::hold(0.0), Ref3::hold(0.0)]),
//!     ..Default::default()
//! };
//! let cmd = ctl.update(0.002, &meas, &r);
//! // Every error is 0: F = (0, 0, m_o·g), a level set-point, no torque.
//! assert_eq!(cmd.u, [p.m_o * p.g, 0.0, 0.0, 0.0]);
//! ```

use super::altitude::DELTA_Z_MIN;
use super::settings::{nonneg, positive, tilt, SettingsError};
use super::state::{CtrlState, NC};
use super::status::StatusFlags;
use super::{safe_out, Command};
use super::{ControlLaw, Estimates, Measurement, Probe, Ref3, Reference, RhsOut, Truth};
use crate::math::{all_finite, asin_clipped, clamp, sincos};
use crate::model::{idx, Mixer, OmegaPhiDef, VehicleParams};

/// First of three velocity-integrator slots (x, y, z) \[m\].
pub const VEL_INT: usize = 0;
/// First of three rate-integrator slots (φ̇, θ̇, ψ̇) \[rad\].
pub const RATE_INT: usize = 3;
/// First of three rate low-pass slots (φ̇, θ̇, ψ̇) [rad/s].
pub const RATE_FILT: usize = 6;

/// PX4's i-factor rate scale: 400°/s [rad/s] (RateControl.cpp).
const I_FACTOR_RATE: f64 = 400.0 * core::f64::consts::PI / 180.0;

/// Gains and limits of the cascaded PID baseline. Defaults: [`PidSettings::with_model`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PidSettings {
    /// [1/s] horizontal position gain K_p,xy (PX4 MPC_XY_P: 0.95).
    pub pos_p_xy: f64,
    /// [1/s] vertical position gain K_p,z (PX4 MPC_Z_P: 1).
    pub pos_p_z: f64,
    /// [1/s] horizontal velocity P gain K_v,xy (PX4 MPC_XY_VEL_P_ACC: 1.8).
    pub vel_p_xy: f64,
    /// [1/s²] horizontal velocity I gain K_i,xy (PX4 MPC_XY_VEL_I_ACC: 0.4).
    ///
    /// The states ∫e_v,x, ∫e_v,y are limited to ±`acc_xy_max`/K_i,xy (stopped there, clamped
    /// after every step; module docs, step 2), so the contribution is within ±`acc_xy_max`.
    pub vel_i_xy: f64,
    /// [1/s] vertical velocity P gain K_v,z (PX4 MPC_Z_VEL_P_ACC: 4).
    pub vel_p_z: f64,
    /// [1/s²] vertical velocity I gain K_i,z (PX4 MPC_Z_VEL_I_ACC: 2).
    ///
    /// The state ∫e_v,z is limited to ±g/K_i,z (stopped there, clamped after every step;
    /// module docs, step 2), as PX4 constrains its state `_vel_int(2)` to ±g.
    pub vel_i_z: f64,
    /// [m/s²] horizontal acceleration limit (PX4 MPC_ACC_HOR_MAX: 5).
    pub acc_xy_max: f64,
    /// \[rad\] tilt limit θ_max, in (0, π/2) (PX4 MPC_TILTMAX_AIR: 45° = 0.7854).
    pub tilt_max: f64,
    /// \[N\] lowest collective thrust, > 0 (default 0.1·m_o·g; Remark 1 needs U₁ > 0).
    pub thrust_min: f64,
    /// \[N\] highest collective thrust, > `thrust_min` (default 4kΩ_max², all rotors at Ω_max).
    pub thrust_max: f64,
    /// [1/s] roll/pitch attitude gain K_att (PX4 MC_ROLL_P = MC_PITCH_P: 6.5).
    pub att_p: f64,
    /// [1/s] yaw attitude gain K_att,ψ (PX4 MC_YAW_P: 2.8).
    pub att_p_yaw: f64,
    /// [rad/s] roll/pitch rate set-point limit (PX4 MC_ROLLRATE_MAX: 220°/s = 3.8397).
    pub rate_max: f64,
    /// [rad/s] yaw rate set-point limit (PX4 MC_YAWRATE_MAX: 200°/s = 3.4907).
    pub rate_max_yaw: f64,
    /// [1/s] roll/pitch rate P gain K_ω (pole placement, ζ = 1 with `att_p`: 4·6.5 = 26).
    pub rate_p: f64,
    /// [1/s²] roll/pitch rate I gain K_ωi (PX4 ratio I/P = 4/3 1/s: 34.667).
    pub rate_i: f64,
    /// \[1\] roll/pitch rate D gain K_ωd (PX4 ratio D/P = 0.02 s: 0.52).
    pub rate_d: f64,
    /// [1/s] yaw rate P gain (pole placement, ζ = 1 with `att_p_yaw`: 4·2.8 = 11.2).
    pub rate_p_yaw: f64,
    /// [1/s²] yaw rate I gain (PX4 ratio I/P = 1/2 1/s: 5.6).
    pub rate_i_yaw: f64,
    /// \[1\] yaw rate D gain (PX4 MC_YAWRATE_D: 0).
    pub rate_d_yaw: f64,
    /// [rad/s²] limit of the rate integral's contribution K_ωi·∫e_ω (PX4 MC_RR_INT_LIM = 0.3
    /// of full torque: 0.3·l·k·Ω_max²/I_x, 97.10 for Table 1).
    ///
    /// It limits the integrator *state*, as PX4's `RateControl` constrains its integrator
    /// `_rate_int` after every update (so the integral unwinds as soon as the error reverses):
    /// ∫e_ω stops at ±L, L = `rate_int_lim`/K_ωi (its rate is 0 while it is at or beyond ±L
    /// and the rate points outwards) and is clamped into [−L, L] after every integration
    /// step. The contribution is K_ωi times the state as it is, so it is within ±`rate_int_lim`
    /// at every step, and at an integrator's intermediate stages beyond it by at most a chord.
    /// With K_ωi = 0 the integrator is held at 0.
    pub rate_int_lim: f64,
    /// \[s\] time constant τ_d of the derivative low-pass (PX4 IMU_DGYRO_CUTOFF 30 Hz:
    /// 1/(2π·30) = 0.0053052).
    pub tau_d: f64,
    /// The nominal model: mass m_o, inertias, mixer (for Ω_Φ).
    pub model: VehicleParams,
    /// Ω_Φ sign convention (must match the plant's, spec §1.5 gap 3).
    pub omega_phi_def: OmegaPhiDef,
}

impl PidSettings {
    /// The defaults of the module documentation, scaled to a nominal model.
    pub fn with_model(model: VehicleParams) -> Self {
        let f_max = 4.0 * model.k * model.omega_max * model.omega_max;
        let tau_full = model.l * model.k * model.omega_max * model.omega_max;
        let att_p = 6.5;
        let att_p_yaw = 2.8;
        let rate_p = 4.0 * att_p;
        let rate_p_yaw = 4.0 * att_p_yaw;
        let ix = if model.ix > 0.0 { model.ix } else { 1.0 };
        Self {
            pos_p_xy: 0.95,
            pos_p_z: 1.0,
            vel_p_xy: 1.8,
            vel_i_xy: 0.4,
            vel_p_z: 4.0,
            vel_i_z: 2.0,
            acc_xy_max: 5.0,
            tilt_max: core::f64::consts::FRAC_PI_4,
            thrust_min: 0.1 * model.m_o * model.g,
            thrust_max: f_max,
            att_p,
            att_p_yaw,
            rate_max: 220f64.to_radians(),
            rate_max_yaw: 200f64.to_radians(),
            rate_p,
            rate_i: rate_p * 4.0 / 3.0,
            rate_d: rate_p * 0.02,
            rate_p_yaw,
            rate_i_yaw: rate_p_yaw * 0.5,
            rate_d_yaw: 0.0,
            rate_int_lim: 0.3 * tau_full / ix,
            tau_d: 1.0 / (2.0 * core::f64::consts::PI * 30.0),
            model,
            omega_phi_def: OmegaPhiDef::NetSpinPlusZ,
        }
    }

    /// Check every field: gains ≥ 0 (P gains and limits > 0), tilt in (0, π/2),
    /// 0 < thrust_min < thrust_max, and a valid model.
    pub fn validate(&self) -> Result<(), SettingsError> {
        // The model first: the defaults are derived from it.
        if self.model.validate().is_err() {
            return Err(SettingsError {
                field: "model",
                value: f64::NAN,
                allowed: "a valid vehicle model",
            });
        }
        for (field, v) in [
            ("pid.pos_p_xy", self.pos_p_xy),
            ("pid.pos_p_z", self.pos_p_z),
            ("pid.vel_p_xy", self.vel_p_xy),
            ("pid.vel_p_z", self.vel_p_z),
            ("pid.acc_xy_max", self.acc_xy_max),
            ("pid.thrust_min", self.thrust_min),
            ("pid.att_p", self.att_p),
            ("pid.att_p_yaw", self.att_p_yaw),
            ("pid.rate_max", self.rate_max),
            ("pid.rate_max_yaw", self.rate_max_yaw),
            ("pid.rate_p", self.rate_p),
            ("pid.rate_p_yaw", self.rate_p_yaw),
            ("pid.tau_d", self.tau_d),
        ] {
            positive(field, v)?;
        }
        for (field, v) in [
            ("pid.vel_i_xy", self.vel_i_xy),
            ("pid.vel_i_z", self.vel_i_z),
            ("pid.rate_i", self.rate_i),
            ("pid.rate_d", self.rate_d),
            ("pid.rate_i_yaw", self.rate_i_yaw),
            ("pid.rate_d_yaw", self.rate_d_yaw),
            ("pid.rate_int_lim", self.rate_int_lim),
        ] {
            nonneg(field, v)?;
        }
        tilt("pid.tilt_max", self.tilt_max)?;
        if !(self.thrust_max.is_finite() && self.thrust_max > self.thrust_min) {
            return Err(SettingsError {
                field: "pid.thrust_max",
                value: self.thrust_max,
                allowed: "finite and > pid.thrust_min",
            });
        }
        Ok(())
    }
}

impl Default for PidSettings {
    fn default() -> Self {
        Self::with_model(VehicleParams::table1())
    }
}

/// Wrap an angle to (−π, π].
pub(crate) fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * core::f64::consts::PI;
    let r = a - two_pi * libm::floor((a + core::f64::consts::PI) / two_pi);
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// The nominal parameters of a law without adaptation, as [`Estimates`].
pub(crate) fn nominal_estimates(model: &VehicleParams, m_p: f64) -> Estimates {
    let t = Truth::from_vehicle(model, 0.0);
    Estimates {
        beta_phi: t.beta_phi,
        beta_theta: t.beta_theta,
        beta_psi: t.beta_psi,
        m_p,
        mass: model.m_o + m_p,
        // No projection set: reported as inside (−1) for spec §5 M8.
        f: [-1.0; 3],
        f_mass: -1.0,
        ..Default::default()
    }
}

/// The true parameters in the plain (physical-sign) parameterisation.
pub(crate) fn truth_estimates(model: &VehicleParams, truth: &Truth) -> Estimates {
    Estimates {
        beta_phi: truth.beta_phi,
        beta_theta: truth.beta_theta,
        beta_psi: truth.beta_psi,
        beta_z2: truth.m_p,
        m_p: truth.m_p,
        mass: model.m_o + truth.m_p,
        ..Default::default()
    }
}

/// The cascaded PID baseline.
#[derive(Clone, Debug)]
pub struct Pid {
    s: PidSettings,
    mixer: Mixer,
}

impl Pid {
    /// Build from validated settings.
    pub fn new(settings: PidSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            s: settings,
            mixer: Mixer::new(&settings.model, settings.omega_phi_def),
        })
    }

    /// Build for flight: this law reads no truth, so this is [`Pid::new`].
    pub fn for_flight(settings: PidSettings) -> Result<Self, SettingsError> {
        Self::new(settings)
    }

    /// The settings.
    pub fn settings(&self) -> &PidSettings {
        &self.s
    }

    /// Limits L of the velocity integrator *states* ∫e_v \[m\]: `acc_xy_max`/K_i,xy (x, y) and
    /// g/K_i,z (z, as PX4), so the contribution K_i∫e_v is within ±`acc_xy_max` (±g) at every
    /// step; 0 for a zero gain (the state held at 0).
    fn vel_int_lim(&self) -> [f64; 3] {
        let s = &self.s;
        let l = |a: f64, k: f64| if k > 0.0 { a / k } else { 0.0 };
        let xy = l(s.acc_xy_max, s.vel_i_xy);
        [xy, xy, l(s.model.g, s.vel_i_z)]
    }

    /// Limits of the rate integrators \[rad\].
    fn rate_int_lim(&self) -> [f64; 3] {
        let s = &self.s;
        let l = |k: f64| if k > 0.0 { s.rate_int_lim / k } else { 0.0 };
        [l(s.rate_i), l(s.rate_i), l(s.rate_i_yaw)]
    }
}

impl ControlLaw for Pid {
    fn initial_state(&self) -> CtrlState {
        [0.0; NC]
    }

    fn initial_state_at(&self, meas: &Measurement) -> CtrlState {
        // The D term's low-pass of φ̇, θ̇, ψ̇ starts at the measured rates.
        let mut xc = self.initial_state();
        for (i, r) in [meas.x[idx::DPHI], meas.x[idx::DTHETA], meas.x[idx::DPSI]]
            .into_iter()
            .enumerate()
        {
            if r.is_finite() {
                xc[RATE_FILT + i] = r;
            }
        }
        xc
    }

    fn rhs<P: Probe>(
        &self,
        _t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        use idx::*;
        let x = &meas.x;
        let s = &self.s;
        let m = &s.model;
        if !(all_finite(x) && all_finite(xc) && r.is_finite()) {
            return safe_out(m, probe, StatusFlags::NONFINITE_INPUT);
        }
        let mut flags = StatusFlags::NONE;
        let mut dxc = [0.0; NC];
        let g = m.g;
        let mass = m.m_o;

        // 1.-2. Position P and velocity PI. Without position references only z runs.
        let xy = r.xy;
        let pos = [x[X], x[Y], x[Z]];
        let vel = [x[VX], x[VY], x[VZ]];
        let refs: [Ref3; 3] = match xy {
            Some([rx, ry]) => [rx, ry, r.z],
            None => [Ref3::default(), Ref3::default(), r.z],
        };
        let kp = [s.pos_p_xy, s.pos_p_xy, s.pos_p_z];
        let kv = [s.vel_p_xy, s.vel_p_xy, s.vel_p_z];
        let ki = [s.vel_i_xy, s.vel_i_xy, s.vel_i_z];
        let mut e_v = [0.0; 3];
        let mut a = [0.0; 3];
        let first_axis = if xy.is_some() { 0 } else { 2 };
        for i in first_axis..3 {
            let v_sp = kp[i] * (refs[i].r - pos[i]) + refs[i].rd;
            e_v[i] = v_sp - vel[i];
            a[i] = kv[i] * e_v[i] + ki[i] * xc[VEL_INT + i] + refs[i].rdd;
        }

        // 3. Acceleration → thrust: horizontal acceleration limit, vertical thrust first.
        let a_xy_n = crate::math::sqrt(a[0] * a[0] + a[1] * a[1]);
        let mut a_xy = [a[0], a[1]];
        if a_xy_n > s.acc_xy_max {
            let k = s.acc_xy_max / a_xy_n;
            a_xy = [a[0] * k, a[1] * k];
            flags |= StatusFlags::REFERENCE_CLIPPED;
        }
        let f_z_raw = mass * (g + a[2]);
        let f_z = clamp(f_z_raw, s.thrust_min, s.thrust_max);
        let sat_hi = f_z_raw > s.thrust_max;
        let sat_lo = f_z_raw < s.thrust_min;
        flags.set_if(sat_hi || sat_lo, StatusFlags::SATURATED);
        let f_xy_max = {
            let tilt = f_z * libm::tan(s.tilt_max);
            let left = s.thrust_max * s.thrust_max - f_z * f_z;
            let left = crate::math::sqrt(if left > 0.0 { left } else { 0.0 });
            if tilt < left {
                tilt
            } else {
                left
            }
        };
        let mut f_xy = [mass * a_xy[0], mass * a_xy[1]];
        let f_xy_n = crate::math::sqrt(f_xy[0] * f_xy[0] + f_xy[1] * f_xy[1]);
        if f_xy_n > f_xy_max {
            let k = f_xy_max / f_xy_n;
            f_xy = [f_xy[0] * k, f_xy[1] * k];
            flags |= StatusFlags::REFERENCE_CLIPPED;
        }

        // Velocity-integrator derivatives with PX4's anti-windup.
        if xy.is_some() {
            // Tracking anti-windup with gain 2/K_v on the acceleration actually realised.
            let arw = 2.0 / s.vel_p_xy;
            for i in 0..2 {
                let a_real = f_xy[i] / mass;
                dxc[VEL_INT + i] = e_v[i] - (a[i] - a_real) * arw;
            }
        }
        let stop_z = (sat_hi && e_v[2] > 0.0) || (sat_lo && e_v[2] < 0.0);
        dxc[VEL_INT + 2] = if stop_z { 0.0 } else { e_v[2] };
        let lim = self.vel_int_lim();
        for i in 0..3 {
            // The state is clamped in post_step; do not push further into the clamp.
            let v = xc[VEL_INT + i];
            if (v >= lim[i] && dxc[VEL_INT + i] > 0.0) || (v <= -lim[i] && dxc[VEL_INT + i] < 0.0) {
                dxc[VEL_INT + i] = 0.0;
            }
        }

        // Attitude set-point and thrust.
        let (att_sp, att_ff, u1) = match xy {
            Some(_) => {
                let f = [f_xy[0], f_xy[1], f_z];
                let n = crate::math::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
                // f_z ≥ thrust_min > 0, so n > 0.
                let d = [f[0] / n, f[1] / n, f[2] / n];
                let (sp, cp) = sincos(x[PSI]);
                let d1 = d[0] * cp + d[1] * sp;
                let d2 = d[0] * sp - d[1] * cp;
                let (phi_sp, c) = asin_clipped(d2);
                flags.set_if(c, StatusFlags::REFERENCE_CLIPPED);
                let theta_sp = libm::atan2(d1, d[2]);
                ([phi_sp, theta_sp, r.psi.r], [0.0, 0.0, r.psi.rd], n)
            }
            None => {
                let mut dz = libm::cos(x[PHI]) * libm::cos(x[THETA]);
                if dz < DELTA_Z_MIN {
                    dz = DELTA_Z_MIN;
                    flags |= StatusFlags::SINGULAR;
                }
                let u1 = clamp(f_z / dz, s.thrust_min, s.thrust_max);
                (
                    [r.phi.r, r.theta.r, r.psi.r],
                    [r.phi.rd, r.theta.rd, r.psi.rd],
                    u1,
                )
            }
        };

        // 4. Attitude P → rate set-points.
        let att = [x[PHI], x[THETA], x[PSI]];
        let rates = [x[DPHI], x[DTHETA], x[DPSI]];
        let k_att = [s.att_p, s.att_p, s.att_p_yaw];
        let r_max = [s.rate_max, s.rate_max, s.rate_max_yaw];
        let mut e_w = [0.0; 3];
        for i in 0..3 {
            let mut e = att_sp[i] - att[i];
            if i == 2 {
                e = wrap_pi(e);
            }
            let w_sp = clamp(k_att[i] * e + att_ff[i], -r_max[i], r_max[i]);
            e_w[i] = w_sp - rates[i];
        }

        // 5. Rate PID → torques.
        let inertia = [m.ix, m.iy, m.iz];
        let kw = [s.rate_p, s.rate_p, s.rate_p_yaw];
        let kwi = [s.rate_i, s.rate_i, s.rate_i_yaw];
        let kwd = [s.rate_d, s.rate_d, s.rate_d_yaw];
        let mut u = [u1, 0.0, 0.0, 0.0];
        let mut w_dot = [0.0; 3];
        for i in 0..3 {
            w_dot[i] = (rates[i] - xc[RATE_FILT + i]) / s.tau_d;
            u[1 + i] =
                inertia[i] * (kw[i] * e_w[i] + kwi[i] * xc[RATE_INT + i] - kwd[i] * w_dot[i]);
        }
        let omega_phi = self.mixer.omega_phi_from_u1u4(u[0], u[3]);
        let cmd = Command { u, omega_phi };
        if !(all_finite(&cmd.u) && omega_phi.is_finite()) {
            return safe_out(m, probe, flags | StatusFlags::NONFINITE_OUTPUT);
        }
        let resp = probe.respond(&cmd);
        flags.set_if(resp.saturated, StatusFlags::SATURATED);

        let rlim = self.rate_int_lim();
        for i in 0..3 {
            dxc[RATE_FILT + i] = w_dot[i];
            // PX4 RateControl: integrate less for large errors, never while saturated.
            let q = e_w[i] / I_FACTOR_RATE;
            let i_factor = 1.0 - q * q;
            let i_factor = if i_factor > 0.0 { i_factor } else { 0.0 };
            let v = xc[RATE_INT + i];
            let mut d = if resp.saturated {
                0.0
            } else {
                i_factor * e_w[i]
            };
            if (v >= rlim[i] && d > 0.0) || (v <= -rlim[i] && d < 0.0) {
                d = 0.0;
            }
            dxc[RATE_INT + i] = d;
        }
        if !all_finite(&dxc) {
            dxc = [0.0; NC];
            flags |= StatusFlags::NONFINITE_OUTPUT;
        }
        let att_ref = [
            Ref3 {
                r: att_sp[0],
                rd: att_ff[0],
                rdd: if xy.is_some() { 0.0 } else { r.phi.rdd },
            },
            Ref3 {
                r: att_sp[1],
                rd: att_ff[1],
                rdd: if xy.is_some() { 0.0 } else { r.theta.rdd },
            },
            r.psi,
        ];
        RhsOut {
            cmd,
            dxc,
            flags,
            att_ref,
        }
    }

    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        let mut flags = StatusFlags::NONE;
        for v in xc.iter_mut() {
            if !v.is_finite() {
                *v = 0.0;
                flags |= StatusFlags::NONFINITE_OUTPUT;
            }
        }
        // Integrator limits (PX4 clamps the integral after every update).
        let vl = self.vel_int_lim();
        let rl = self.rate_int_lim();
        for i in 0..3 {
            xc[VEL_INT + i] = clamp(xc[VEL_INT + i], -vl[i], vl[i]);
            xc[RATE_INT + i] = clamp(xc[RATE_INT + i], -rl[i], rl[i]);
        }
        flags
    }

    fn estimates(&self, _meas: &Measurement, _xc: &CtrlState) -> Estimates {
        nominal_estimates(&self.s.model, 0.0)
    }

    fn expected(&self, _meas: &Measurement, truth: &Truth) -> Estimates {
        truth_estimates(&self.s.model, truth)
    }
}
