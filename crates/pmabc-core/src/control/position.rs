//! Position loop → attitude references, eq. (44) (spec §2.9; errata E30, E31), and the
//! second-order command filter that supplies ṙ and r̈ (Farrell et al. 2009).
//!
//! | Paper symbol | Code | Unit |
//! |---|---|---|
//! | z₉ = x₁ − x₁d, α₅, z₁₀ = x₂ − α₅ | `ex` | m, m/s, m/s |
//! | z₁₁ = x₃ − x₃d, α₆, z₁₂ = x₄ − α₆ | `ey` | m, m/s, m/s |
//! | β̂ = m̂/U₁ (E31: m̂, not the unknown m) | `beta` | s²/m |
//! | u_x, u_y | `ux`, `uy` | 1 (sines) |
//! | φ_c, θ_c | `phi_c`, `theta_c` | rad |

use super::channel::{alpha_dot, errors, Errors};
use super::settings::{AlphaDotForm, PositionGains, PositionToAngle};
use super::Ref3;
use crate::math::{asin_clipped, clamp, sincos};

/// Output of the position law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionOut {
    /// Roll command φ_c \[rad\].
    pub phi_c: f64,
    /// Pitch command θ_c \[rad\].
    pub theta_c: f64,
    /// True when u_x, u_y or an asin argument was clipped.
    pub clipped: bool,
    /// Errors of the x channel.
    pub ex: Errors,
    /// Errors of the y channel.
    pub ey: Errors,
}

/// Static configuration of the position loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Position {
    /// Table 2 X/Y gains and the filter.
    pub gains: PositionGains,
    /// α̇ form ((44) prints the "+" form, so `PaperMixed` reads as Plus).
    pub alpha_dot: AlphaDotForm,
    /// Inversion (E30).
    pub mode: PositionToAngle,
}

impl Position {
    /// Eq. (44) with E30, E31 (spec §2.9):
    /// `u_x = −z₉ + β̂α̇₅ − c_x2z₁₀`, `u_y = −z₁₁ + β̂α̇₆ − c_y2z₁₂`, clipped to ±sin θ_max;
    /// `φ_c = asin(u_xS_ψ − u_yC_ψ)`, `θ_c = asin((u_xC_ψ + u_yS_ψ)/C_φc)` (the y channel
    /// drives roll). `mass_hat` is m̂ and `u1` the current thrust command (guarded > 0).
    #[allow(clippy::too_many_arguments)]
    pub fn commands(
        &self,
        x: f64,
        vx: f64,
        y: f64,
        vy: f64,
        psi: f64,
        rx: &Ref3,
        ry: &Ref3,
        mass_hat: f64,
        u1: f64,
    ) -> PositionOut {
        let g = &self.gains;
        let form = match self.alpha_dot {
            AlphaDotForm::PaperMixed => AlphaDotForm::PaperPlus,
            f => f,
        };
        let ex = errors(g.c_x1, x, vx, rx);
        let ey = errors(g.c_y1, y, vy, ry);
        let beta = mass_hat / u1;
        let lim = libm::sin(g.tilt_max);
        let ux_raw = -ex.z_a + beta * alpha_dot(form, g.c_x1, vx, rx, true) - g.c_x2 * ex.z_r;
        let uy_raw = -ey.z_a + beta * alpha_dot(form, g.c_y1, vy, ry, true) - g.c_y2 * ey.z_r;
        let ux = clamp(ux_raw, -lim, lim);
        let uy = clamp(uy_raw, -lim, lim);
        let mut clipped = ux != ux_raw || uy != uy_raw;
        let (phi_c, theta_c) = match self.mode {
            PositionToAngle::Corrected => {
                let (sp, cp) = sincos(psi);
                let (phi_c, c1) = asin_clipped(ux * sp - uy * cp);
                // C_φc ≥ cos(asin(√2·sin θ_max)) > 0 for θ_max < π/4; for larger limits the
                // argument is clipped by asin_clipped, which is what keeps it finite.
                let cphi = libm::cos(phi_c);
                let (theta_c, c2) = asin_clipped((ux * cp + uy * sp) / cphi);
                clipped |= c1 || c2;
                (phi_c, theta_c)
            }
            PositionToAngle::Paper => {
                let (theta_c, c1) = asin_clipped(ux);
                let (phi_c, c2) = asin_clipped(uy);
                clipped |= c1 || c2;
                (phi_c, theta_c)
            }
        };
        PositionOut {
            phi_c,
            theta_c,
            clipped,
            ex,
            ey,
        }
    }

    /// Second-order command filter (spec §2.9): states (r, ṙ), r̈ = ω_n²(cmd − r) − 2ζω_nṙ.
    /// Returns the reference triple handed to the attitude channel.
    pub fn filter(&self, cmd: f64, r: f64, rd: f64) -> Ref3 {
        let wn = self.gains.filter_wn;
        let rdd = wn * wn * (cmd - r) - 2.0 * self.gains.filter_zeta * wn * rd;
        Ref3 { r, rd, rdd }
    }
}
