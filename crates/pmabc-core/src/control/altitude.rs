//! Altitude loop with the payload-mass estimator, eqs. (35)-(43) (spec §2.8; errata E8,
//! E25-E29) and the composite mass law of spec §6.2.
//!
//! | Paper symbol | Code | Unit |
//! |---|---|---|
//! | z₇ = x₅ − x₅d, α₄, z₈ = x₆ − α₄ | `z7`, `alpha4`, `z8` | m, m/s, m/s |
//! | Δ_z = C_θC_φ | `delta_z` | 1 |
//! | g + α̇₄ | `g_c` (control), `g_u` (update) | m/s² |
//! | U_o, U_p, U₁ | `u_o`, `u_p`, `u1` | N |
//! | β̂_z2 (≈ m_p/Δ_z; m̂_p for `Unified`) | `beta_hat` | kg |
//! | m̂ = m_o + β̂_z2Δ_z | [`Altitude::mass_hat`] | kg |
//! | w, y_f, φ_f, ε (spec §6.2) | `w`, `y_f`, `phi_f`, `eps` | m/s, N, m/s², N |

use super::adaptation::di::{magnitude, update_law, Sign};
use super::adaptation::projection::ConvexSet;
use super::channel::{alpha_dot, errors, Errors};
use super::settings::{
    AlphaDotForm, AltUpdateSign, AltitudeGains, AltitudeStructure, DiForm, MassLaw, ProjectionMode,
    SignSource,
};
use super::status::StatusFlags;
use super::Ref3;

/// Smallest Δ_z = C_θC_φ used in divisions: cos(1.5 rad) ≈ 0.0707. Remark 2 bounds the angles
/// below π/2; beyond 1.5 rad the model itself is outside its validity (the runner stops at
/// 1.5 rad too), so this guard only keeps the command finite while that is detected.
pub const DELTA_Z_MIN: f64 = 0.0707;

/// Measured and estimated quantities of the altitude loop at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltitudeInput {
    /// z = x₅ \[m\].
    pub z: f64,
    /// ż = x₆ [m/s].
    pub vz: f64,
    /// z reference and derivatives.
    pub r: Ref3,
    /// Δ_z = C_θC_φ (already guarded).
    pub delta_z: f64,
    /// β̂_z2 \[kg\].
    pub beta_hat: f64,
    /// Filter state w (filtered ż) [m/s].
    pub w: f64,
    /// Filter state y_f (filtered U₁Δ_z) \[N\].
    pub y_f: f64,
}

/// Output of the altitude control law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AltitudeLaw {
    /// U₁ = U_o + U_p \[N\].
    pub u1: f64,
    /// Errors z₇, α₄, z₈.
    pub e: Errors,
    /// g + α̇₄ as used in the update law [m/s²].
    pub g_u: f64,
}

/// Static configuration of the altitude loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Altitude {
    /// Table 2 "Z" gains.
    pub gains: AltitudeGains,
    /// Known vehicle mass m_o \[kg\] (no hat in (39)).
    pub m_o: f64,
    /// g [m/s²].
    pub g: f64,
    /// Structure (E27).
    pub structure: AltitudeStructure,
    /// Update sign (E25).
    pub update_sign: AltUpdateSign,
    /// DI form of the mass law.
    pub di: DiForm,
    /// DI sign source of the mass law (E28).
    pub sign: SignSource,
    /// Gradient or composite.
    pub law: MassLaw,
    /// α̇ form (the printed altitude laws all use the "+" form, so `PaperMixed` reads as Plus).
    pub alpha_dot: AlphaDotForm,
    /// Projection operator for the mass interval.
    pub projection: ProjectionMode,
    /// Mass bounds as a one-dimensional box (`Unbounded` when the estimate is not projected).
    pub bounds: ConvexSet<1>,
    /// The interval reported by spec §5 M8 (the bounds, or [0, m_p,max] when unbounded).
    pub report: ConvexSet<1>,
}

impl Altitude {
    fn form(&self) -> AlphaDotForm {
        match self.alpha_dot {
            AlphaDotForm::PaperMixed => AlphaDotForm::PaperPlus,
            f => f,
        }
    }

    /// Eqs. (39) and (42) (`PaperSplit`), their variants, with E8, E9, E26 (sign(β_z) = +1):
    ///
    /// * `PaperSplit`: U_o = −z₇ + (m_o/Δ_z)(g + α̇₄) − c_z2z₈, U_p = −z₇ + β̂_z2(g + α̇₄ − c_z2z₈);
    /// * `SplitOutside`: U_p = −z₇ + β̂_z2(g + α̇₄) − c_z2z₈;
    /// * `Unified`: U₁ = [−z₇ − c_z2z₈ + (m_o + m̂_p)(g + α̇₄)]/Δ_z.
    #[inline(always)]
    pub fn law(&self, inp: &AltitudeInput) -> AltitudeLaw {
        let gn = &self.gains;
        let e = errors(gn.c_z1, inp.z, inp.vz, &inp.r);
        let ad = alpha_dot(self.form(), gn.c_z1, inp.vz, &inp.r, false);
        let g_c = self.g + ad;
        let (z7, z8, b) = (e.z_a, e.z_r, inp.beta_hat);
        let u1 = match self.structure {
            AltitudeStructure::PaperSplit => {
                let u_o = -z7 + (self.m_o / inp.delta_z) * g_c - gn.c_z2 * z8;
                let u_p = -z7 + b * (g_c - gn.c_z2 * z8);
                u_o + u_p
            }
            AltitudeStructure::SplitOutside => {
                let u_o = -z7 + (self.m_o / inp.delta_z) * g_c - gn.c_z2 * z8;
                let u_p = -z7 + b * g_c - gn.c_z2 * z8;
                u_o + u_p
            }
            AltitudeStructure::Unified => (-z7 - gn.c_z2 * z8 + (self.m_o + b) * g_c) / inp.delta_z,
        };
        // `form()` never returns `PaperMixed`, so α̇₄ in the update law is the same
        // expression as in the control law: g_u = g_c.
        AltitudeLaw { u1, e, g_u: g_c }
    }

    /// Estimated payload mass m̂_p \[kg\]: β̂_z2Δ_z for the split structures, m̂_p for `Unified`.
    pub fn payload_hat(&self, beta_hat: f64, delta_z: f64) -> f64 {
        match self.structure {
            AltitudeStructure::Unified => beta_hat,
            _ => beta_hat * delta_z,
        }
    }

    /// Reported total mass estimate m̂ = m_o + m̂_p \[kg\] (spec §2.8).
    pub fn mass_hat(&self, beta_hat: f64, delta_z: f64) -> f64 {
        self.m_o + self.payload_hat(beta_hat, delta_z)
    }

    /// The true parameter in this structure's parameterisation: β_z2 = m_p/Δ_z (split) or m_p.
    pub fn truth(&self, m_p: f64, delta_z: f64) -> f64 {
        match self.structure {
            AltitudeStructure::Unified => m_p,
            _ => m_p / delta_z,
        }
    }

    /// The update law of β̂_z2 (42) with E25 and E28, projected onto the mass interval, and
    /// the derivatives of the prediction filters (spec §6.2): ẇ = (ż − w)/τ_m,
    /// ẏ_f = (U₁Δ_z − y_f)/τ_m.
    ///
    /// Corrected sign: β̂̇_z2 = γ_z1[−z₈(g + α̇₄) + DI_z]; composite adds −γκφ_fε with
    /// φ_f = (ż − w)/τ_m + g and ε = (m_o + m̂_p)φ_f − y_f ≈ −m̃_pφ_f.
    ///
    /// Returns (β̂̇_z2, ẇ, ẏ_f, flags).
    #[inline(always)]
    pub fn adapt(
        &self,
        inp: &AltitudeInput,
        law: &AltitudeLaw,
        accel_z: f64,
        truth: Option<f64>,
    ) -> (f64, f64, f64, StatusFlags) {
        let gn = &self.gains;
        let mut flags = StatusFlags::NONE;
        let z8 = law.e.z_r;
        let phi_f = (inp.vz - inp.w) / gn.tau_m + self.g;
        let eps = (self.m_o + self.payload_hat(inp.beta_hat, inp.delta_z)) * phi_f - inp.y_f;
        let su = match self.update_sign {
            AltUpdateSign::Corrected => 1.0,
            AltUpdateSign::PaperLiteral => -1.0,
        };
        let tau = su * (-z8 * law.g_u);
        let d = magnitude(gn.kd_z1, gn.ki_z1, accel_z - inp.r.rdd, inp.vz - inp.r.rd);
        let s = if matches!(self.di, DiForm::Off) {
            0.0
        } else {
            let sign = Sign {
                truth,
                nominal: 0.0,
                estimate: inp.beta_hat,
                prediction_error: eps,
            };
            sign.eval(self.sign).unwrap_or_else(|| {
                flags |= StatusFlags::ORACLE_MISSING;
                0.0
            })
        };
        // The printed (42) has the DI inside the z₈ bracket with the opposite sign of the
        // gradient term: −γz₈[(g + α̇₄) − S D] = γ(τ + z₈ S D), i.e. literal direction +su.
        let mut raw = update_law(self.di, gn.gamma_z1, tau, z8, s, d, su, inp.beta_hat, 0.0);
        if let MassLaw::Composite { kappa } = self.law {
            raw += gn.gamma_z1 * (-kappa * phi_f * eps);
        }
        let (p, active) =
            self.bounds
                .project(self.projection, &[inp.beta_hat], &[gn.gamma_z1], [raw]);
        flags.set_if(active, StatusFlags::PROJECTION_ACTIVE);
        let w_dot = (inp.vz - inp.w) / gn.tau_m;
        let yf_dot = (law.u1 * inp.delta_z - inp.y_f) / gn.tau_m;
        (p[0], w_dot, yf_dot, flags)
    }
}
