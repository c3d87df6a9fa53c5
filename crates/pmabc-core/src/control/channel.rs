//! The generic attitude channel (spec §2.2): one template for roll, pitch and yaw.
//!
//! Multiplying the rate equation by β₁ = 1/bᵢ gives model (18):
//! `β₁ż_r = Σ_{j≥2} βⱼYⱼ + β₁(ϱ − Qχ) + U − β₁α̇`.
//!
//! | Paper symbol | Code | Unit |
//! |---|---|---|
//! | x_a, x_r (x₇, x₈ for roll) | `x_a`, `x_r` | rad, rad/s |
//! | x_d, ẋ_d, ẍ_d | `r.r`, `r.rd`, `r.rdd` | rad, rad/s, rad/s² |
//! | z₁ (= z_a), z₂ (= z_r) | `z_a`, `z_r` | rad, rad/s |
//! | α₁, α̇₁ | `alpha`, `alpha_dot` | rad/s, rad/s² |
//! | c_φ1, c_φ2 | `gains.c1`, `gains.c2` | 1/s, N·m·s/rad |
//! | β̂_φ1…β̂_φ3 | `beta_hat[0..3]` | kg·m² |
//! | Yⱼ (j ≥ 2) | `y[j-1]` | rad²/s², rad/s · rad/s |
//! | τⱼ (23) | `tau[j-1]` | |
//! | ϱ̂, χ̂, d̂ | `rho_hat`, `chi_hat`, `d_hat` | rad/s², rad/(s²·m), N·m |
//! | s₁ = sgn(β₁) = +1 (Remark 1) | `S1` | |

use super::adaptation::di::{magnitude, signs, update_laws};
use super::adaptation::disturbance::{rates, DistRates};
use super::adaptation::projection::ConvexSet;
use super::settings::{
    AlphaDotForm, AttitudeGains, DiForm, DistEstLaw, ProjectionMode, SignSource,
};
use super::status::StatusFlags;
use super::Ref3;
use crate::lanes::{Flags, Lanes, Real};

/// s₁ = sgn(β₁): the inertia is positive (Remark 1, bᵢ > 0), so this is known.
pub const S1: f64 = 1.0;

/// The backstepping error coordinates of one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors<T = f64> {
    /// z_a = x_a − x_d, eq. (14).
    pub z_a: T,
    /// α = −c₁z_a + ẋ_d, eq. (16).
    pub alpha: T,
    /// z_r = x_r − α, eq. (14).
    pub z_r: T,
}

/// Eqs. (14) and (16): z_a = x_a − x_d, α = −c₁z_a + ẋ_d, z_r = x_r − α.
#[inline]
pub fn errors<T: Real>(c1: f64, x_a: T, x_r: T, r: &Ref3<T>) -> Errors<T> {
    let z_a = x_a - r.r;
    let alpha = T::splat(-c1) * z_a + r.rd;
    Errors {
        z_a,
        alpha,
        z_r: x_r - alpha,
    }
}

/// α̇ under a form (spec §2.1, E9). `in_update` selects the printed update-law form for
/// `PaperMixed` (Plus in update laws, Minus in control laws).
///
/// Corrected: α̇ = −c₁(ẋ − ẋ_d) + ẍ_d, the exact derivative of α = −c₁(x − x_d) + ẋ_d.
#[inline]
pub fn alpha_dot<T: Real>(form: AlphaDotForm, c1: f64, x_r: T, r: &Ref3<T>, in_update: bool) -> T {
    let e_rate = x_r - r.rd;
    let c1 = T::splat(-c1);
    match form {
        AlphaDotForm::Corrected => c1 * e_rate + r.rdd,
        AlphaDotForm::PaperPlus => (c1 + r.rdd) * e_rate,
        AlphaDotForm::PaperMinus => (c1 - r.rdd) * e_rate,
        AlphaDotForm::PaperMixed => {
            if in_update {
                (c1 + r.rdd) * e_rate
            } else {
                (c1 - r.rdd) * e_rate
            }
        }
    }
}

/// Measured and estimated quantities of one channel at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelInput<const N: usize, T = f64> {
    /// Angle x_a \[rad\].
    pub x_a: T,
    /// Rate x_r [rad/s].
    pub x_r: T,
    /// Reference and its derivatives.
    pub r: Ref3<T>,
    /// Regressors Yⱼ for j ≥ 2 in `y[1..]` (spec §2.5-2.7); `y[0]` is ignored.
    pub y: [T; N],
    /// β̂.
    pub beta_hat: [T; N],
    /// ϱ̂ [rad/s²].
    pub rho_hat: T,
    /// χ̂ (0 for yaw).
    pub chi_hat: T,
    /// d̂ (lumped law only) [N·m].
    pub d_hat: T,
}

impl<const N: usize> ChannelInput<N> {
    /// The inputs of L flights as one lane input (lane i = `rows[i]`), for the laws over
    /// [`crate::lanes::Lanes`].
    pub fn gather<const L: usize>(rows: &[Self; L]) -> ChannelInput<N, Lanes<L>> {
        let g = |f: &dyn Fn(&Self) -> f64| Lanes::from_fn(|i| f(&rows[i]));
        ChannelInput {
            x_a: g(&|c| c.x_a),
            x_r: g(&|c| c.x_r),
            r: Ref3 {
                r: g(&|c| c.r.r),
                rd: g(&|c| c.r.rd),
                rdd: g(&|c| c.r.rdd),
            },
            y: core::array::from_fn(|j| g(&|c| c.y[j])),
            beta_hat: core::array::from_fn(|j| g(&|c| c.beta_hat[j])),
            rho_hat: g(&|c| c.rho_hat),
            chi_hat: g(&|c| c.chi_hat),
            d_hat: g(&|c| c.d_hat),
        }
    }
}

/// The control part of one channel: the command and what the update laws need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelLaw<const N: usize, T = f64> {
    /// Torque command U [N·m].
    pub u: T,
    /// Error coordinates.
    pub e: Errors<T>,
    /// Tuning functions τⱼ, eq. (23).
    pub tau: [T; N],
}

/// Static configuration of one attitude channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel<const N: usize> {
    /// Gains of Table 2.
    pub gains: AttitudeGains,
    /// Recoil constant Q \[m\] (0 for yaw: no χ).
    pub q: f64,
    /// Whether the channel has a recoil estimator χ̂ (roll and pitch).
    pub has_chi: bool,
    /// α̇ form.
    pub alpha_dot: AlphaDotForm,
    /// DI form.
    pub di: DiForm,
    /// DI sign source.
    pub sign: SignSource,
    /// Disturbance estimator law.
    pub dist: DistEstLaw,
    /// Projection operator.
    pub projection: ProjectionMode,
    /// Convex set of β̂.
    pub set: ConvexSet<N>,
    /// Nominal prior β_nom.
    pub nominal: [f64; N],
    /// Direction of the printed DI term per parameter (−1 for j = 1, 2; +1 for j = 3).
    pub literal_dir: [f64; N],
}

impl<const N: usize> Channel<N> {
    /// Eqs. (28)/(31) and (23) with E9, E11, E18 (spec §2.2):
    /// `U = −s₁z_a − c₂z_r − Σ_{j≥2} β̂ⱼYⱼ − β̂₁(ϱ̂ − Qχ̂ − α̇)`,
    /// `τ₁ = s₁z_r(ϱ̂ − Qχ̂ − α̇)`, `τⱼ = s₁z_rYⱼ`.
    ///
    /// With the lumped law (spec §6.5) the term β̂₁(ϱ̂ − Qχ̂) is replaced by d̂ and τ₁ = −s₁z_rα̇.
    pub fn law<T: Real>(&self, inp: &ChannelInput<N, T>) -> ChannelLaw<N, T> {
        let g = &self.gains;
        let e = errors(g.c1, inp.x_a, inp.x_r, &inp.r);
        let ad_c = alpha_dot(self.alpha_dot, g.c1, inp.x_r, &inp.r, false);
        // Only `PaperMixed` prints a different α̇ in the update law; every other form gives
        // the same expression for both, so it is evaluated once.
        let ad_u = if matches!(self.alpha_dot, AlphaDotForm::PaperMixed) {
            alpha_dot(self.alpha_dot, g.c1, inp.x_r, &inp.r, true)
        } else {
            ad_c
        };
        let lumped = matches!(self.dist, DistEstLaw::Lumped { .. });
        let (dist_hat, dist_term) = if lumped {
            (T::splat(0.0), inp.d_hat)
        } else {
            let d = inp.rho_hat - T::splat(self.q) * inp.chi_hat;
            (d, inp.beta_hat[0] * d)
        };
        let s1 = T::splat(S1);
        let mut u =
            T::splat(-S1) * e.z_a - T::splat(g.c2) * e.z_r - dist_term + inp.beta_hat[0] * ad_c;
        let mut tau = [T::splat(0.0); N];
        tau[0] = s1 * e.z_r * (dist_hat - ad_u);
        for j in 1..N {
            u -= inp.beta_hat[j] * inp.y[j];
            tau[j] = s1 * e.z_r * inp.y[j];
        }
        ChannelLaw { u, e, tau }
    }

    /// Update laws of one channel: β̂̇ (29) with projection (32), and ϱ̂̇, χ̂̇, d̂̇ (26).
    ///
    /// `accel` is the measured (or oracle) ẋ_r used by the DI term; `truth` the true β when
    /// the simulator supplies it. Returns β̂̇, the disturbance rates and raised flags.
    #[inline(always)]
    pub fn adapt<T: Real>(
        &self,
        inp: &ChannelInput<N, T>,
        law: &ChannelLaw<N, T>,
        accel: T,
        truth: Option<&[T; N]>,
    ) -> ([T; N], DistRates<T>, T::Flags) {
        let g = &self.gains;
        let mut flags = T::Flags::NONE;
        let accel_err = accel - inp.r.rdd;
        let rate_err = inp.x_r - inp.r.rd;
        // The gains of the first N parameters (Table 2 rows hold three for every channel).
        let mut gamma = [0.0; N];
        gamma.copy_from_slice(&g.gamma[..N]);
        let mut d = [T::splat(0.0); N];
        for j in 0..N {
            d[j] = magnitude(g.kd[j], g.ki[j], accel_err, rate_err);
        }
        // The sign source and the DI form are settings: resolved once per channel, not per j.
        let needs_sign = matches!(self.di, DiForm::PaperLiteral | DiForm::LyapunovConsistent);
        let s = if needs_sign {
            signs(
                self.sign,
                truth,
                &self.nominal,
                &inp.beta_hat,
                T::splat(0.0),
            )
            .unwrap_or_else(|| {
                flags.raise(StatusFlags::ORACLE_MISSING);
                [T::splat(0.0); N]
            })
        } else {
            [T::splat(0.0); N]
        };
        let raw = update_laws(
            self.di,
            &gamma,
            &law.tau,
            law.e.z_r,
            &s,
            &d,
            &self.literal_dir,
            &inp.beta_hat,
            &self.nominal,
        );
        // With projection off the set is only reported (M8), never enforced.
        let (beta_dot, active) = self
            .set
            .project(self.projection, &inp.beta_hat, &gamma, raw);
        flags.raise_where(active, StatusFlags::PROJECTION_ACTIVE);
        // sgn(β₁ − β̂₁) is read only by the printed laws with an oracle sign.
        let needs_oracle = matches!(
            self.dist,
            DistEstLaw::PaperPitchYaw { oracle_sign: true }
                | DistEstLaw::Paper26 { oracle_sign: true }
        );
        let s_tilde = if needs_oracle {
            truth.map(|t| crate::math::sgn(t[0] - inp.beta_hat[0]))
        } else {
            None
        };
        if needs_oracle && s_tilde.is_none() {
            flags.raise(StatusFlags::ORACLE_MISSING);
        }
        let mut dr = rates(
            self.dist,
            g.gamma_rho,
            g.gamma_chi,
            self.q,
            T::splat(S1) * law.e.z_r,
            s_tilde,
        );
        if !self.has_chi {
            dr.chi = T::splat(0.0);
        }
        (beta_dot, dr, flags)
    }

    /// The channel's Lyapunov function (spec §2.2):
    /// `V = ½z_a² + (β₁/2)z_r² + Σⱼ β̃ⱼ²/(2γⱼ) + β₁(ϱ̃²/γ_ϱ + χ̃²/γ_χ)`.
    ///
    /// Terms with a zero rate γ are left out (their estimate is constant).
    pub fn lyapunov(
        &self,
        e: &Errors,
        beta: &[f64; N],
        beta_hat: &[f64; N],
        rho_tilde: f64,
        chi_tilde: f64,
    ) -> f64 {
        let g = &self.gains;
        let mut v = 0.5 * e.z_a * e.z_a + 0.5 * beta[0] * e.z_r * e.z_r;
        for j in 0..N {
            if g.gamma[j] > 0.0 {
                let bt = beta[j] - beta_hat[j];
                v += bt * bt / (2.0 * g.gamma[j]);
            }
        }
        if g.gamma_rho > 0.0 {
            v += beta[0] * rho_tilde * rho_tilde / g.gamma_rho;
        }
        if self.has_chi && g.gamma_chi > 0.0 {
            v += beta[0] * chi_tilde * chi_tilde / g.gamma_chi;
        }
        v
    }
}
