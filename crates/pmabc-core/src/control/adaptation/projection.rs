//! Projection modification, eq. (32), Lemma 3 / eq. (12) (spec §2.4, §6.4; errata E19-E21).
//!
//! | Symbol | Code | Meaning |
//! |---|---|---|
//! | f(β̂) = ‖β̂‖² − β_M² | [`ConvexSet::f`] | convex function; ξ = {f ≤ 0} (E19) |
//! | ∇f = 2β̂ | `grad` | its gradient |
//! | Γ = diag(γⱼ) | `gamma` | adaptation rates |
//! | β̂̇ (unprojected) | `raw` | Γ(τ + DI) |
//!
//! The standard rule removes the outward normal component of β̂̇ only on (or outside) the
//! boundary *and* when β̂̇ points outwards, which is the rule the paper states in its own §I.A;
//! the printed test β̂ᵀ∇f > 0 is almost always true (E20) and is kept as `PaperLiteral`.

use crate::control::settings::ProjectionMode;
use crate::lanes::{Mask, Real};
use crate::math::{clamp, norm2};

/// A closed convex set for N estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConvexSet<const N: usize> {
    /// Ball ‖β̂‖ ≤ radius (the paper's ξ with f = ‖β̂‖² − β_M²).
    Ball {
        /// β_M > 0.
        radius: f64,
    },
    /// Box lo ≤ β̂ ≤ hi component-wise.
    Box {
        /// Lower bounds.
        lo: [f64; N],
        /// Upper bounds.
        hi: [f64; N],
    },
    /// No set (projection off): f ≡ −∞ in effect; reported as −1.
    Unbounded,
}

impl<const N: usize> ConvexSet<N> {
    /// The set's defining function: ‖β̂‖² − β_M² for a ball (E19: ξ = {f ≤ 0}); for a box the
    /// largest bound violation max(lo − β̂, β̂ − hi) (≤ 0 inside). Spec §5 M8 uses this value.
    pub fn f(&self, beta: &[f64; N]) -> f64 {
        match self {
            ConvexSet::Ball { radius } => norm2(beta) - radius * radius,
            ConvexSet::Box { lo, hi } => {
                let mut m = f64::NEG_INFINITY;
                for i in 0..N {
                    m = m.max(lo[i] - beta[i]).max(beta[i] - hi[i]);
                }
                m
            }
            ConvexSet::Unbounded => -1.0,
        }
    }

    /// True when β̂ lies in the set.
    pub fn contains(&self, beta: &[f64; N]) -> bool {
        self.f(beta) <= 0.0
    }

    /// Discrete re-projection after an accepted step (spec §2.4): the nearest point of the
    /// set (radial scaling for a ball, clamping for a box). Returns true when β̂ moved.
    pub fn reproject(&self, beta: &mut [f64; N]) -> bool {
        match self {
            ConvexSet::Ball { radius } => {
                let n2 = norm2(beta);
                if n2 > radius * radius && n2.is_finite() {
                    let s = radius / crate::math::sqrt(n2);
                    for b in beta.iter_mut() {
                        *b *= s;
                    }
                    // Rounding may leave ‖β̂‖ one ulp above β_M; shrink until inside so that
                    // f ≤ 0 holds exactly (spec M8: max f ≤ 1e-12).
                    while norm2(beta) > radius * radius {
                        for b in beta.iter_mut() {
                            *b *= 1.0 - f64::EPSILON;
                        }
                    }
                    true
                } else {
                    false
                }
            }
            ConvexSet::Box { lo, hi } => {
                let mut moved = false;
                for i in 0..N {
                    let c = clamp(beta[i], lo[i], hi[i]);
                    moved |= c != beta[i];
                    beta[i] = c;
                }
                moved
            }
            ConvexSet::Unbounded => false,
        }
    }

    /// Apply a projection operator to the unprojected update `raw` = Γ(τ + DI) at β̂.
    /// Returns the projected update and whether the operator changed it.
    ///
    /// Eq. (32) with E20 (`Standard`), eq. (12) (the tangent-plane projection), KKK Lemma E.1
    /// (`weighted`), and the Lavretsky–Gibson smooth operator (spec §6.4).
    #[inline(always)]
    pub fn project<T: Real>(
        &self,
        mode: ProjectionMode,
        beta: &[T; N],
        gamma: &[f64; N],
        raw: [T; N],
    ) -> ([T; N], T::Mask) {
        match (self, mode) {
            (_, ProjectionMode::Off) | (ConvexSet::Unbounded, _) => (raw, T::Mask::splat(false)),
            (ConvexSet::Ball { radius }, mode) => project_ball(mode, *radius, beta, gamma, raw),
            (ConvexSet::Box { lo, hi }, mode) => project_box(mode, lo, hi, beta, raw),
        }
    }
}

/// Relative tolerance of "on the boundary" (f ≥ −1e-12·β_M²): a few ulps of ‖β̂‖², so a
/// re-projected estimate still counts as on the sphere.
pub const BOUNDARY_TOL: f64 = 1e-12;

/// Σᵢ aᵢbᵢ in index order: the same sum as [`crate::math::dot`] (its fold from −0 adds
/// nothing), over one lane type.
#[inline]
fn dot_n<const N: usize, T: Real>(a: &[T; N], b: &[T; N]) -> T {
    let mut acc = a[0] * b[0];
    for i in 1..N {
        acc += a[i] * b[i];
    }
    acc
}

fn project_ball<const N: usize, T: Real>(
    mode: ProjectionMode,
    radius: f64,
    beta: &[T; N],
    gamma: &[f64; N],
    raw: [T; N],
) -> ([T; N], T::Mask) {
    // ∇f = 2β̂; the factor 2 cancels in every ratio below, so β̂ itself is used.
    let zero = T::splat(0.0);
    let g2 = dot_n(beta, beta);
    // At β̂ = 0 the ball's gradient vanishes; the origin is interior (radius > 0). A NaN ‖β̂‖²
    // has no normal either: raw is left unchanged.
    let has_normal = g2.gt(zero);
    let r2 = T::splat(radius * radius);
    let outward = dot_n(beta, &raw);
    let remove = |scale: T, weighted: bool| -> [T; N] {
        let mut out = raw;
        if weighted {
            let mut den = zero;
            for i in 0..N {
                den += beta[i] * T::splat(gamma[i]) * beta[i];
            }
            let ok = den.gt(zero);
            for i in 0..N {
                let o = out[i] - scale * T::splat(gamma[i]) * beta[i] * outward / den;
                out[i] = T::select(ok, o, out[i]);
            }
        } else {
            for i in 0..N {
                out[i] -= scale * beta[i] * outward / g2;
            }
        }
        out
    };
    let on_boundary = (g2 - r2).ge(T::splat(-BOUNDARY_TOL) * r2);
    let (active, scale, weighted) = match mode {
        ProjectionMode::Off => (T::Mask::splat(false), zero, false),
        // As printed (E20): active whenever β̂ᵀ∇f = 2‖β̂‖² > 0, inside the ball as well, and for
        // any direction of β̂̇ (docs/errata.md N1).
        ProjectionMode::PaperLiteral => (has_normal, T::splat(1.0), false),
        ProjectionMode::Standard { weighted } => (
            has_normal & on_boundary & outward.gt(zero),
            T::splat(1.0),
            weighted,
        ),
        ProjectionMode::Smooth { eps } => {
            // Clamped to 1 outside the outer sphere (docs/errata.md, N2): there the operator
            // equals the standard one. Unclamped, an RK stage outside the ball makes it a stiff
            // inward spring (f_ε = 34 at 2·θ_max), which blew up the practical preset at the
            // recoil with the dirty-derivative DI.
            let f_eps = ((T::splat(1.0 + eps) * g2 - r2) / (T::splat(eps) * r2)).min(T::splat(1.0));
            (has_normal & f_eps.gt(zero) & outward.gt(zero), f_eps, false)
        }
    };
    // The removal is computed only when some lane needs it (for one flight: when the operator
    // is active), and each lane keeps its own result.
    if active.any() {
        let removed = remove(scale, weighted);
        let mut out = raw;
        for i in 0..N {
            out[i] = T::select(active, removed[i], raw[i]);
        }
        (out, active)
    } else {
        (raw, active)
    }
}

fn project_box<const N: usize, T: Real>(
    mode: ProjectionMode,
    lo: &[f64; N],
    hi: &[f64; N],
    beta: &[T; N],
    raw: [T; N],
) -> ([T; N], T::Mask) {
    let zero = T::splat(0.0);
    let mut out = raw;
    let mut active = T::Mask::splat(false);
    for i in 0..N {
        let (l, h, b, r) = (T::splat(lo[i]), T::splat(hi[i]), beta[i], raw[i]);
        // A box is the intersection of 2N half-spaces, each with a constant gradient ±eᵢ, so
        // the projection acts component-wise and weighting by Γ changes nothing.
        let scale = match mode {
            ProjectionMode::Off => zero,
            // The literal ball test has no box analogue; the standard rule is used.
            ProjectionMode::PaperLiteral | ProjectionMode::Standard { .. } => {
                let out_hi = b.ge(h) & r.gt(zero);
                let out_lo = b.le(l) & r.lt(zero);
                T::select(out_hi | out_lo, T::splat(1.0), zero)
            }
            ProjectionMode::Smooth { eps } => {
                let c = T::splat(0.5) * (l + h);
                let w = T::splat(0.5) * (h - l);
                let s = (b - c) / w;
                let f_eps = ((T::splat(1.0 + eps) * s * s - T::splat(1.0)) / T::splat(eps))
                    .min(T::splat(1.0));
                T::select(f_eps.gt(zero) & (s * r).gt(zero), f_eps, zero)
            }
        };
        let on = scale.gt(zero);
        out[i] = T::select(on, r - scale * r, out[i]);
        active = active | on;
    }
    (out, active)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dot;

    #[test]
    fn standard_is_tangent_on_boundary_and_leaves_inward_alone() {
        let set = ConvexSet::Ball { radius: 1.0 };
        let beta = [0.6, 0.8, 0.0];
        let g = [1.0, 2.0, 3.0];
        let mode = ProjectionMode::Standard { weighted: false };
        let (p, act) = set.project(mode, &beta, &g, [1.0, 1.0, 0.5]);
        assert!(act);
        assert!(dot(&p, &beta).abs() < 1e-15);
        let inward = [-1.0, -1.0, 0.5];
        assert_eq!(set.project(mode, &beta, &g, inward), (inward, false));
        // Interior point: untouched whatever the direction.
        let inner = [0.1, 0.1, 0.1];
        assert!(!set.project(mode, &inner, &g, [5.0, 5.0, 5.0]).1);
    }

    #[test]
    fn paper_literal_freezes_the_norm_even_inwards() {
        let set = ConvexSet::Ball { radius: 1.0 };
        let beta = [1.0, 0.0, 0.0];
        let (p, act) = set.project(
            ProjectionMode::PaperLiteral,
            &beta,
            &[1.0; 3],
            [-1.0, 0.3, 0.0],
        );
        assert!(act);
        assert_eq!(p[0], 0.0);
        // Inside the ball the printed test β̂ᵀ∇f = 2‖β̂‖² > 0 holds too: the radial component
        // is removed there as well. Only β̂ = 0 (no normal) leaves the update alone.
        let inner = [0.1, 0.0, 0.0];
        let (p, act) = set.project(
            ProjectionMode::PaperLiteral,
            &inner,
            &[1.0; 3],
            [-1.0, 0.3, 0.0],
        );
        assert!(act);
        assert_eq!(p, [0.0, 0.3, 0.0]);
        let zero = [0.0; 3];
        assert!(
            !set.project(
                ProjectionMode::PaperLiteral,
                &zero,
                &[1.0; 3],
                [-1.0, 0.3, 0.0]
            )
            .1
        );
    }

    #[test]
    fn reprojection_lands_inside() {
        let set = ConvexSet::Ball { radius: 0.0128 };
        let mut b = [0.3, -0.2, 0.1];
        assert!(set.reproject(&mut b));
        assert!(set.f(&b) <= 0.0);
        let bx = ConvexSet::Box {
            lo: [0.0, -1.0],
            hi: [2.0, 1.0],
        };
        let mut c = [3.0, -4.0];
        assert!(bx.reproject(&mut c));
        assert_eq!(c, [2.0, -1.0]);
    }
}
