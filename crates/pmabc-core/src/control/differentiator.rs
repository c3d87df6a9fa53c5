//! Levant's robust exact differentiator: the accelerations of the DI term from the measured
//! rates (spec §6.3, second option; `AccelSource::Levant`).
//!
//! The first-order differentiator of a signal f whose second derivative is bounded,
//! |f̈| ≤ L (Levant 1998, "Robust exact differentiation via sliding mode technique",
//! Automatica 34(3); in the homogeneous form of Levant 2003, "Higher-order sliding modes,
//! differentiation and output-feedback control", Int. J. Control 76(9/10), eq. (8) with
//! n = 1):
//!
//! `ż₀ = −λ₁ L^{1/2} |z₀ − f|^{1/2} sgn(z₀ − f) + z₁`, `ż₁ = −λ₀ L sgn(z₀ − f)`,
//!
//! with λ₁ = [`LAMBDA1`] and λ₀ = [`LAMBDA0`]. In continuous time z₀ = f and z₁ = ḟ exactly
//! after a finite time, whatever the initial error; sampled or integrated with a step τ, the
//! errors are of order L·τ² for z₀ and L·τ for z₁ (Levant 1998, Theorem 2). So where the
//! dirty derivative `s/(τ_f s + 1)` lags a changing acceleration by τ_f, this one follows it
//! exactly while |f̈| ≤ L, at the price of a chattering of amplitude ~λ₀·L·dt in z₁ (the sign
//! term) at an integration step dt: L is the one tuning knob, a bound on the jerk of the rates
//! the law differentiates (rad/s³ for φ̇, θ̇, ψ̇; m/s³ for ż).
//!
//! | Symbol | Code | Unit (for f = φ̇) |
//! |---|---|---|
//! | f | `f` | rad/s |
//! | z₀, z₁ | `z0`, `z1` (controller slots `ACC_FILT + i`, `ACC_RATE + i`) | rad/s, rad/s² |
//! | L | `lipschitz` | rad/s³ |
//! | λ₀, λ₁ | [`LAMBDA0`], [`LAMBDA1`] | 1 |
//!
//! The estimate handed to the DI term is z₁, the state (continuous in time), not ż₀, which
//! carries the |z₀ − f|^{1/2} term.

use crate::math::{sgn, sqrt};

/// λ₀ = 1.1: Levant's (1998, 2003) parameter of the integral sign term for n = 1 (with
/// L = 1); any λ₀ > 1 makes the sliding set attractive, and 1.1 with λ₁ = 1.5 is the pair
/// Levant gives for first-order differentiation.
pub const LAMBDA0: f64 = 1.1;

/// λ₁ = 1.5: Levant's parameter of the square-root term for n = 1 (see [`LAMBDA0`]).
pub const LAMBDA1: f64 = 1.5;

/// The differentiator's state derivatives (ż₀, ż₁) for the states (z₀, z₁), the measured
/// signal f and the bound L ≥ |f̈| (module docs). Finite for finite inputs (the square root
/// is of |z₀ − f| ≥ 0; sgn(0) = 0).
///
/// ```
/// use pmabc_core::control::differentiator::levant;
/// // On the sliding set (z₀ = f) the state z₁ is the derivative: ż₀ = z₁ and ż₁ = 0.
/// assert_eq!(levant(2.0, 0.5, 2.0, 100.0), (0.5, 0.0));
/// // Above the signal, both derivatives pull down.
/// let (d0, d1) = levant(2.01, 0.5, 2.0, 100.0);
/// assert!((d0 - (0.5 - 1.5 * 10.0 * 0.1)).abs() < 1e-12 && (d1 + 110.0).abs() < 1e-12);
/// ```
#[inline]
pub fn levant(z0: f64, z1: f64, f: f64, lipschitz: f64) -> (f64, f64) {
    let e = z0 - f;
    let s = sgn(e);
    let z0_dot = -LAMBDA1 * sqrt(lipschitz) * sqrt(e.abs()) * s + z1;
    let z1_dot = -LAMBDA0 * lipschitz * s;
    (z0_dot, z1_dot)
}
