//! Equations of motion, eq. (1)/(3), with erratum E1 corrected (spec §1.2).
//!
//! State `X = [x, ẋ, y, ẏ, z, ż, φ, φ̇, θ, θ̇, ψ, ψ̇]` (named indices in [`idx`]); z-up inertial
//! frame, ZYX Euler angles, rotational dynamics written directly in Euler-angle rates (the
//! paper's near-hover model, which the controller is derived for).
//!
//! | Symbol | Code | Unit |
//! |---|---|---|
//! | x₁…x₁₂ | `x[0]`…`x[11]` | m, m/s, rad, rad/s |
//! | m(t) = m_o + m_p(t) | `mass` | kg |
//! | ϱ_φ, ϱ_θ, ϱ_ψ (45) | `ext.rho` | rad/s² |
//! | d = Qχ (recoil) | `ext.recoil` | rad/s² |
//! | Ω_Φ | `omega_phi` | rad/s |

use crate::math::sincos;
use crate::model::params::{Coeffs, VehicleParams};

/// Number of plant states.
pub const NX: usize = 12;

/// The plant state vector `[x, ẋ, y, ẏ, z, ż, φ, φ̇, θ, θ̇, ψ, ψ̇]`.
pub type PlantState = [f64; NX];

/// Named indices into [`PlantState`] (0-based; the paper's x₁ is `X`).
pub mod idx {
    /// x₁ = x \[m\].
    pub const X: usize = 0;
    /// x₂ = ẋ [m/s].
    pub const VX: usize = 1;
    /// x₃ = y \[m\].
    pub const Y: usize = 2;
    /// x₄ = ẏ [m/s].
    pub const VY: usize = 3;
    /// x₅ = z \[m\].
    pub const Z: usize = 4;
    /// x₆ = ż [m/s].
    pub const VZ: usize = 5;
    /// x₇ = φ \[rad\].
    pub const PHI: usize = 6;
    /// x₈ = φ̇ [rad/s].
    pub const DPHI: usize = 7;
    /// x₉ = θ \[rad\].
    pub const THETA: usize = 8;
    /// x₁₀ = θ̇ [rad/s].
    pub const DTHETA: usize = 9;
    /// x₁₁ = ψ \[rad\].
    pub const PSI: usize = 10;
    /// x₁₂ = ψ̇ [rad/s].
    pub const DPSI: usize = 11;
}

/// Sign of the roll→y coupling in ÿ (spec §1.2, erratum E1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum YAccelSign {
    /// ÿ = (U₁/m)(S_θC_φS_ψ − S_φC_ψ): the y-component of the unit thrust direction R·e₃.
    /// Default.
    #[default]
    Standard,
    /// ÿ = (U₁/m)(S_θC_φS_ψ + S_φC_ψ) as printed in (1) and (3); not a unit vector.
    Paper,
}

/// Plant options that switch printed and corrected forms.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct PlantOptions {
    /// Sign of the roll→y coupling (default `standard`).
    pub y_accel: YAccelSign,
}

/// Everything that acts on the plant besides the four commands: the paper's disturbances and
/// a general injection API (forces, torques) for users' own disturbances.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ExternalInputs {
    /// ϱ_φ, ϱ_θ, ϱ_ψ: angular-acceleration disturbances of eq. (45) [rad/s²], added to φ̈, θ̈, ψ̈.
    pub rho: [f64; 3],
    /// d_φ = Qχ_φ, d_θ = Qχ_θ: recoil angular decelerations [rad/s²], subtracted from φ̈, θ̈.
    pub recoil: [f64; 2],
    /// External force in the inertial frame \[N\] (wind, recoil kick, tethers…), divided by m(t).
    pub force: [f64; 3],
    /// External torque about the body axes [N·m], divided by the axis inertia.
    pub torque: [f64; 3],
}

/// The sines and cosines S_φ, C_φ, S_θ, C_θ, S_ψ, C_ψ of eq. (1) for one attitude, computed
/// once per right-hand-side evaluation so that the plant's thrust direction and the
/// controller's Δ_z = C_θC_φ (eq. (35)) share them (the simulator's closed loop does).
///
/// Every value is exactly `libm::sincos` of its angle, so a consumer that uses these
/// instead of its own `libm::cos`/`libm::sincos` computes bit for bit the same result
/// (libm's `cos` and the cosine of its `sincos` are the same kernel on the same reduced
/// argument).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeTrig {
    /// (S_φ, C_φ): sine and cosine of roll φ.
    pub phi: (f64, f64),
    /// (S_θ, C_θ): sine and cosine of pitch θ.
    pub theta: (f64, f64),
    /// (S_ψ, C_ψ): sine and cosine of yaw ψ.
    pub psi: (f64, f64),
}

impl AttitudeTrig {
    /// The sines and cosines of the state's φ, θ, ψ.
    ///
    /// ```
    /// use pmabc_core::model::{idx, plant::AttitudeTrig};
    /// let mut x = [0.0; 12];
    /// x[idx::THETA] = core::f64::consts::FRAC_PI_2;
    /// let t = AttitudeTrig::of(&x);
    /// assert_eq!(t.phi, (0.0, 1.0));
    /// assert!((t.theta.0 - 1.0).abs() < 1e-15 && t.theta.1.abs() < 1e-15);
    /// ```
    #[inline]
    pub fn of(x: &PlantState) -> Self {
        Self {
            phi: sincos(x[idx::PHI]),
            theta: sincos(x[idx::THETA]),
            psi: sincos(x[idx::PSI]),
        }
    }
}

/// Unit thrust direction R·e₃ for ZYX Euler angles under a ÿ sign convention.
///
/// Eq. (1) with E1: `(S_θC_φC_ψ + S_φS_ψ, S_θC_φS_ψ − S_φC_ψ, C_θC_φ)`.
pub fn thrust_direction(phi: f64, theta: f64, psi: f64, sign: YAccelSign) -> [f64; 3] {
    thrust_direction_trig(
        &AttitudeTrig {
            phi: sincos(phi),
            theta: sincos(theta),
            psi: sincos(psi),
        },
        sign,
    )
}

/// [`thrust_direction`] from precomputed sines and cosines (eq. (1) with E1; bit-identical
/// to `thrust_direction` for the trigonometry of the same angles).
#[inline]
pub fn thrust_direction_trig(trig: &AttitudeTrig, sign: YAccelSign) -> [f64; 3] {
    let (sf, cf) = trig.phi;
    let (st, ct) = trig.theta;
    let (sp, cp) = trig.psi;
    let ey = match sign {
        YAccelSign::Standard => st * cf * sp - sf * cp,
        YAccelSign::Paper => st * cf * sp + sf * cp,
    };
    [st * cf * cp + sf * sp, ey, ct * cf]
}

/// Right-hand side of eq. (3) with E1 corrected (spec §1.2).
///
/// `u` holds the commands actually applied (after the actuator model), `omega_phi` the rotor
/// gyroscopic speed evaluated exactly as the controller did (spec §1.5 gap 4), `mass` the total
/// mass m(t) held over the integration step (spec §4.4).
#[allow(clippy::too_many_arguments)]
pub fn derivative(
    c: &Coeffs,
    p: &VehicleParams,
    opts: &PlantOptions,
    mass: f64,
    x: &PlantState,
    u: &[f64; 4],
    omega_phi: f64,
    ext: &ExternalInputs,
) -> PlantState {
    derivative_trig(c, p, opts, mass, x, &AttitudeTrig::of(x), u, omega_phi, ext)
}

/// [`derivative`] (eq. (3) with E1) with the sines and cosines of x's φ, θ, ψ supplied by the
/// caller (`trig` must be [`AttitudeTrig::of`]`(x)`; then the result is bit-identical).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn derivative_trig(
    c: &Coeffs,
    p: &VehicleParams,
    opts: &PlantOptions,
    mass: f64,
    x: &PlantState,
    trig: &AttitudeTrig,
    u: &[f64; 4],
    omega_phi: f64,
    ext: &ExternalInputs,
) -> PlantState {
    use idx::*;
    let e = thrust_direction_trig(trig, opts.y_accel);
    let inv_m = 1.0 / mass;
    let a_t = u[0] * inv_m;
    let (p_r, q_r, r_r) = (x[DPHI], x[DTHETA], x[DPSI]);
    [
        x[VX],
        a_t * e[0] + ext.force[0] * inv_m,
        x[VY],
        a_t * e[1] + ext.force[1] * inv_m,
        x[VZ],
        a_t * e[2] - p.g + ext.force[2] * inv_m,
        p_r,
        // Eq. (3) row 8: a₁x₁₀x₁₂ − a₂Ω_Φx₁₀ + b₁U₂ + ϱ_φ − Qχ_φ.
        c.a1 * q_r * r_r - c.a2 * omega_phi * q_r + c.b1 * (u[1] + ext.torque[0]) + ext.rho[0]
            - ext.recoil[0],
        q_r,
        // Row 10: a₃x₈x₁₂ + a₄Ω_Φx₈ + b₂U₃ + ϱ_θ − Qχ_θ.
        c.a3 * p_r * r_r + c.a4 * omega_phi * p_r + c.b2 * (u[2] + ext.torque[1]) + ext.rho[1]
            - ext.recoil[1],
        r_r,
        // Row 12: a₅x₈x₁₀ + b₃U₄ + ϱ_ψ (no recoil in yaw, as printed).
        c.a5 * p_r * q_r + c.b3 * (u[3] + ext.torque[2]) + ext.rho[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_sign_is_not_a_unit_vector() {
        let e = thrust_direction(0.3, 0.4, 0.7, YAccelSign::Paper);
        let n2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        // Spec §1.2: |e|² = 1 + 4 S_θ C_φ S_φ S_ψ C_ψ for the printed sign.
        let (sf, cf) = sincos(0.3);
        let (st, _) = sincos(0.4);
        let (sp, cp) = sincos(0.7);
        assert!((n2 - (1.0 + 4.0 * st * cf * sf * sp * cp)).abs() < 1e-12);
    }
}
