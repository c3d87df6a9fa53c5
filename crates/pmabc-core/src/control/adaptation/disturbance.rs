//! Disturbance and recoil estimators, eq. (26) and the pitch/yaw laws (spec §2.2, E13, E24),
//! and the lumped alternative of spec §6.5.
//!
//! | Symbol | Code | Unit |
//! |---|---|---|
//! | ϱ̂ | `rho_hat` | rad/s² |
//! | χ̂ | `chi_hat` | rad/(s²·m) (χ = d/Q) |
//! | d̂ = β₁(ϱ − Qχ) | `d_hat` | N·m |
//! | γ_ϱ, γ_χ | `gamma_rho`, `gamma_chi` | Table 2 row 3 (E32) |

use crate::control::settings::DistEstLaw;

/// Time derivatives of the disturbance estimates of one channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DistRates {
    /// ϱ̂̇.
    pub rho: f64,
    /// χ̂̇.
    pub chi: f64,
    /// d̂̇ (lumped law only).
    pub d: f64,
}

/// Eq. (26) and its variants. `s_tilde` is sgn(β₁ − β̂₁) when the simulator supplied the
/// truth (used only by the printed laws with `oracle_sign`), `q` the recoil constant Q.
///
/// * `Corrected`: ϱ̂̇ = (γ_ϱ/2)z_r, χ̂̇ = −(γ_χ/2)Qz_r (the Lyapunov weight is |β₁|, E13);
/// * `PaperPitchYaw`: ϱ̂̇ = (γ_ϱ/2)Sz_r, χ̂̇ = +(γ_χ/2)SQz_r;
/// * `Paper26`: ϱ̂̇ = −(γ_ϱ/2)Sz_r, χ̂̇ = −(γ_χ/2)SQz_r;
/// * `Lumped{γ_d}`: d̂̇ = γ_d z_r (spec §6.5);
/// * `Off`: nothing.
pub fn rates(
    law: DistEstLaw,
    gamma_rho: f64,
    gamma_chi: f64,
    q: f64,
    z_r: f64,
    s_tilde: Option<f64>,
) -> DistRates {
    let s = |oracle: bool| if oracle { s_tilde.unwrap_or(0.0) } else { 1.0 };
    match law {
        DistEstLaw::Corrected => DistRates {
            rho: 0.5 * gamma_rho * z_r,
            chi: -0.5 * gamma_chi * q * z_r,
            d: 0.0,
        },
        DistEstLaw::PaperPitchYaw { oracle_sign } => {
            let s = s(oracle_sign);
            DistRates {
                rho: 0.5 * gamma_rho * s * z_r,
                chi: 0.5 * gamma_chi * s * q * z_r,
                d: 0.0,
            }
        }
        DistEstLaw::Paper26 { oracle_sign } => {
            let s = s(oracle_sign);
            DistRates {
                rho: -0.5 * gamma_rho * s * z_r,
                chi: -0.5 * gamma_chi * s * q * z_r,
                d: 0.0,
            }
        }
        DistEstLaw::Lumped { gamma_d } => DistRates {
            rho: 0.0,
            chi: 0.0,
            d: gamma_d * z_r,
        },
        DistEstLaw::Off => DistRates::default(),
    }
}
