//! The projection modification (spec §2.4, §6.4; errata E19-E21) and the discrete
//! re-projection, checked against the spec's definitions and their geometric consequences.
//!
//! Sets: the ball ξ = {‖β̂‖ ≤ β_M} (f = ‖β̂‖² − β_M², ∇f = 2β̂) and the box lo ≤ β̂ ≤ hi
//! (`adaptation::projection::ConvexSet`). Modes: `Standard{weighted: false}` (Lemma 3 form),
//! `Standard{weighted: true}` (Γ-weighted, KKK Lemma E.1), `Smooth{eps}` (Lavretsky–Gibson).
//!
//! What is proved, and why each tolerance is what it is:
//!
//! * **Formulas.** Every mode equals an independent transcription of its spec formula
//!   (§2.4 table, §6.4), to 1e-13 relative (a few roundings of a rank-one correction). One
//!   documented deviation: outside the outer sphere the code clamps the smooth operator's
//!   f_ε to 1 (docs/errata.md N2), where spec §6.4 leaves it unclamped (f_ε > 1, an inward
//!   push); there the test expects the standard operator.
//! * **Invariance.** Integrating β̂̇ = Proj(β̂, y(t)) with explicit Euler steps from any point
//!   of the set, for update directions y(t) = A cos ωt + B sin ωt (random A, B; ω = 0.5 rad/s,
//!   so y turns by 1 rad over the run and the estimate travels up to ~4β_M: it reaches the
//!   boundary and then slides along it, pushed outwards), stays in the set:
//!   - with `reproject` after each step (as the runner does), f(β̂) ≤ 0 holds *exactly* after
//!     every step (the clamp guarantees it; a ball scaled by β_M/‖β̂‖ may land one ulp
//!     outside, which the code must and does correct);
//!   - *without* re-projection, the excursion outside the set is only the discretisation
//!     error: one step of overshoot when an interior point crosses the boundary (≤ dt·‖y‖),
//!     plus, for a tangent update on a sphere, the growth ‖β̂ + dt·p‖² − ‖β̂‖² = dt²‖p‖² per
//!     step, i.e. ≤ T·dt·Y²/(2β_M) over a horizon T. The test asserts the excursion is below
//!     dt·Y + T·dt·Y²/β_M (twice the sphere term for margin), which → 0 with dt: this is the
//!     continuous-time invariance of ξ that the projection is for.
//! * **Untouched updates.** `Standard` returns y bit-for-bit (and reports inactive) at interior
//!   points for every y, and on or outside the boundary for inward y (∇fᵀy ≤ 0).
//! * **Tangency.** On the boundary with outward y, unweighted `Standard` gives ∇fᵀProj = 0 up to
//!   rounding: |β̂ᵀp| ≤ 16ε‖β̂‖‖y‖ (the correction subtracts two O(‖β̂‖‖y‖) quantities).
//!   Weighted gives ∇fᵀProj ≤ the same rounding bound (it is in fact tangent too:
//!   ∇fᵀ(Γτ − Γ∇f∇fᵀΓτ/∇fᵀΓ∇f) = 0), and satisfies the KKK inequality that makes the
//!   projection terms of V̇ non-positive: β̃ᵀΓ⁻¹(Proj − Γτ) ≥ 0 for every true β in ξ. A fixed
//!   counterexample shows the unweighted form violates that inequality when Γ ≠ γI (E21).
//! * **Smooth operator is Lipschitz in β̂.** Write its correction as f⁺(β̂)·(uᵀy)⁺u with
//!   u = β̂/‖β̂‖. On ρ ≤ ‖β̂‖ ≤ β_M: |∇f_ε| = 2(1+ε)‖β̂‖/(εβ_M²) ≤ 2(1+ε)/(εβ_M), 0 ≤ f⁺ ≤ 1,
//!   ‖(uᵀy)⁺u‖ ≤ ‖y‖, the map u ↦ (uᵀy)⁺u is 2‖y‖-Lipschitz and β̂ ↦ u is 1/ρ-Lipschitz, so
//!   L = ‖y‖·(2(1+ε)/(εβ_M) + 2/ρ). Pairs are drawn in the layer (plus a margin) at distance
//!   ≤ 0.01β_M so that the segment between them stays in that annulus (convexity bounds it
//!   above, the triangle inequality below), and ‖P(a) − P(b)‖ ≤ L‖a − b‖(1 + 1e-9) + rounding
//!   is asserted. The same check on `Standard` fails (it is discontinuous at the sphere),
//!   which shows the bound has teeth. The box version is checked with its 1-D constant
//!   |y_i|·2(1+ε)/(εw) + 0 (the direction is fixed), w the half-width.
//! * **Re-projection** returns the nearest point of the set: β_M·β̂/‖β̂‖ for a ball (within
//!   4 ulps), the clamp for a box (exact), and no point of the set drawn at random is closer.
//!
//! Case counts: 256 per property (the default), 400 Euler steps each for the invariance
//! properties.

use pmabc_core::control::adaptation::projection::ConvexSet;
use pmabc_core::control::settings::ProjectionMode;
use proptest::prelude::*;

const EPS: f64 = f64::EPSILON;

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: &[f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

const MODES: [ProjectionMode; 3] = [
    ProjectionMode::Standard { weighted: false },
    ProjectionMode::Standard { weighted: true },
    ProjectionMode::Smooth { eps: 0.1 },
];

/// A point on (or one rounding outside) the sphere of radius r in direction d, so that the
/// code's test f(β̂) ≥ 0 holds: the spec's "on the boundary".
fn on_sphere(d: &[f64; 3], r: f64) -> [f64; 3] {
    let mut b = scale(d, r / norm(d));
    while dot(&b, &b) < r * r {
        b = scale(&b, 1.0 + EPS);
    }
    b
}

fn nonzero3(lim: f64) -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-lim..lim).prop_filter("non-zero", move |v| norm(v) > 1e-3 * lim)
}

/// Spec §2.4 `Standard` and §6.4 `Smooth` on a ball, transcribed.
fn spec_ball(mode: ProjectionMode, r: f64, b: &[f64; 3], g: &[f64; 3], y: &[f64; 3]) -> [f64; 3] {
    let grad = scale(b, 2.0);
    let gy = dot(&grad, y);
    let f = dot(b, b) - r * r;
    match mode {
        ProjectionMode::Standard { weighted: false } => {
            if f >= 0.0 && gy > 0.0 {
                sub(y, &scale(&grad, gy / dot(&grad, &grad)))
            } else {
                *y
            }
        }
        ProjectionMode::Standard { weighted: true } => {
            // Γτ − Γ∇f∇fᵀΓτ/(∇fᵀΓ∇f) with y = Γτ.
            if f >= 0.0 && gy > 0.0 {
                let g_grad = [g[0] * grad[0], g[1] * grad[1], g[2] * grad[2]];
                sub(y, &scale(&g_grad, gy / dot(&grad, &g_grad)))
            } else {
                *y
            }
        }
        ProjectionMode::Smooth { eps } => {
            let fe = ((1.0 + eps) * dot(b, b) - r * r) / (eps * r * r);
            if fe > 0.0 && gy > 0.0 {
                sub(y, &scale(&grad, gy / dot(&grad, &grad) * fe))
            } else {
                *y
            }
        }
        _ => unreachable!(),
    }
}

proptest! {
    #[test]
    fn ball_modes_match_spec_formulas(
        d in nonzero3(1.0),
        rad in 0.3f64..1.6,
        y in prop::array::uniform3(-5.0f64..5.0),
        g in prop::array::uniform3(0.1f64..13.0),
    ) {
        let r = 1.0;
        let b = scale(&d, rad / norm(&d));
        let set = ConvexSet::Ball { radius: r };
        for mode in MODES {
            let (p, active) = set.project(mode, &b, &g, y);
            // Outside the outer sphere the code clamps f_ε to 1 (docs/errata.md N2): the smooth
            // operator then equals the standard one. Spec §6.4 leaves f_ε unclamped there;
            // Lavretsky–Gibson define the operator on the layer only. Inside the ball both
            // readings coincide and the spec formula is checked.
            let want = match mode {
                ProjectionMode::Smooth { .. } if dot(&b, &b) > r * r => {
                    spec_ball(ProjectionMode::Standard { weighted: false }, r, &b, &g, &y)
                }
                _ => spec_ball(mode, r, &b, &g, &y),
            };
            for i in 0..3 {
                prop_assert!((p[i] - want[i]).abs() <= 1e-13 * (1.0 + norm(&y)), "{:?}: {:?} vs {:?}", mode, p, want);
            }
            prop_assert_eq!(active, want != y);
        }
    }

    #[test]
    fn standard_leaves_interior_and_inward_updates_untouched(
        d in nonzero3(1.0),
        frac in 0.0f64..0.999,
        out in 1.0f64..2.0,
        y in prop::array::uniform3(-5.0f64..5.0),
        g in prop::array::uniform3(0.1f64..13.0),
        r in 0.005f64..2.0,
    ) {
        let set = ConvexSet::Ball { radius: r };
        let interior = scale(&d, frac * r / norm(&d));
        let boundary_or_outside = scale(&on_sphere(&d, r), out);
        for weighted in [false, true] {
            let mode = ProjectionMode::Standard { weighted };
            // Interior: untouched whatever y.
            prop_assert_eq!(set.project(mode, &interior, &g, y), (y, false));
            // On/outside the boundary with inward y (∇fᵀy ≤ 0): untouched.
            let inward = if dot(&boundary_or_outside, &y) <= 0.0 { y } else { scale(&y, -1.0) };
            prop_assert_eq!(set.project(mode, &boundary_or_outside, &g, inward), (inward, false));
        }
    }

    #[test]
    fn standard_on_boundary_is_tangent_and_weighted_is_lyapunov_safe(
        d in nonzero3(1.0),
        y in prop::array::uniform3(-5.0f64..5.0),
        g in prop::array::uniform3(0.1f64..13.0),
        bt in nonzero3(1.0),
        bt_frac in 0.0f64..1.0,
        r in 0.005f64..2.0,
    ) {
        let set = ConvexSet::Ball { radius: r };
        let b = on_sphere(&d, r);
        let ny = norm(&y);
        let round = 16.0 * EPS * norm(&b) * ny;
        let (pu, _) = set.project(ProjectionMode::Standard { weighted: false }, &b, &g, y);
        let (pw, _) = set.project(ProjectionMode::Standard { weighted: true }, &b, &g, y);
        if dot(&b, &y) > 0.0 {
            // Outward: the unweighted projection is tangent, ∇fᵀProj = 0.
            prop_assert!(dot(&b, &pu).abs() <= round, "∇fᵀp = {:e}", 2.0 * dot(&b, &pu));
        }
        // Both never point outward at the boundary (∇fᵀProj ≤ 0 up to rounding).
        prop_assert!(dot(&b, &pu) <= round);
        prop_assert!(dot(&b, &pw) <= round * (1.0 + g.iter().cloned().fold(0.0, f64::max) / g.iter().cloned().fold(f64::MAX, f64::min)));
        // KKK Lemma E.1 (iii): for any true β in the set, β̃ᵀΓ⁻¹(Proj(y) − y) ≥ 0 (up to rounding).
        let beta = scale(&bt, bt_frac * r / norm(&bt));
        let btil = sub(&beta, &b);
        let diff = sub(&pw, &y);
        let lhs = btil[0] * diff[0] / g[0] + btil[1] * diff[1] / g[1] + btil[2] * diff[2] / g[2];
        let scale_l = (norm(&btil) * norm(&diff)) / g.iter().cloned().fold(f64::MAX, f64::min);
        prop_assert!(lhs >= -64.0 * EPS * scale_l, "β̃ᵀΓ⁻¹(Proj − Γτ) = {:e}", lhs);
    }
}

#[test]
fn unweighted_projection_can_break_the_gamma_weighted_lyapunov_inequality() {
    // E21, worked by hand. Γ = diag(0.1, 10, 1), β̂ = u = (1, 1, 0)/√2 on the unit sphere,
    // y = (1, 0, 0) (outward: uᵀy = 0.7071 > 0). Unweighted: p = y − (uᵀy)u = (½, −½, 0), so
    // p − y = (−½, −½, 0). For the truth β = (0.9, −0.3, 0) (‖β‖ = 0.949, inside):
    // β̃ = β − u = (0.19289, −1.00711, 0) and
    // β̃ᵀΓ⁻¹(p − y) = −½(0.19289/0.1 − 1.00711/10) = −½(1.92893 − 0.10071) = −0.91411 < 0:
    // the projection term *raises* V. Weighted: the same quantity is
    // −(β̃ᵀu)(uᵀy)/(uᵀΓu) ≥ 0 because β̃ᵀu = βᵀu − 1 ≤ 0 for every β in the ball; checked on
    // a grid of truths.
    let r = 1.0;
    let set = ConvexSet::Ball { radius: r };
    let b = on_sphere(&[1.0, 1.0, 0.0], r);
    let g = [0.1, 10.0, 1.0];
    let y = [1.0, 0.0, 0.0];
    let (pu, au) = set.project(ProjectionMode::Standard { weighted: false }, &b, &g, y);
    let (pw, aw) = set.project(ProjectionMode::Standard { weighted: true }, &b, &g, y);
    assert!(au && aw);
    let lyap = |p: &[f64; 3], beta: &[f64; 3]| {
        let bt = sub(beta, &b);
        let d = sub(p, &y);
        bt[0] * d[0] / g[0] + bt[1] * d[1] / g[1] + bt[2] * d[2] / g[2]
    };
    let v = lyap(&pu, &[0.9, -0.3, 0.0]);
    assert!((v - (-0.91411)).abs() < 1e-4, "{v}");
    let mut worst_w = f64::MAX;
    for i in -20..=20 {
        for j in -20..=20 {
            for k in -4..=4 {
                let beta = [i as f64 / 20.0, j as f64 / 20.0, k as f64 / 4.0];
                if norm(&beta) <= r {
                    worst_w = worst_w.min(lyap(&pw, &beta));
                }
            }
        }
    }
    assert!(worst_w >= -1e-12, "weighted violated it: {worst_w}");
}

/// One Euler run of `steps` steps of size `dt` with update y(k) = A·cos(ωkdt) + B·sin(ωkdt), ω = 0.5
/// from `b0`; returns (max excursion before any re-projection, whether f ≤ 0 held after every
/// re-projection).
#[allow(clippy::too_many_arguments)]
fn run_ball(
    mode: ProjectionMode,
    r: f64,
    b0: [f64; 3],
    a: [f64; 3],
    bb: [f64; 3],
    g: [f64; 3],
    dt: f64,
    steps: usize,
    reproject: bool,
) -> (f64, bool) {
    let set = ConvexSet::Ball { radius: r };
    let mut b = b0;
    let mut excess: f64 = 0.0;
    let mut inside = true;
    for k in 0..steps {
        let th = 0.5 * k as f64 * dt;
        let y = [
            a[0] * th.cos() + bb[0] * th.sin(),
            a[1] * th.cos() + bb[1] * th.sin(),
            a[2] * th.cos() + bb[2] * th.sin(),
        ];
        let (p, _) = set.project(mode, &b, &g, y);
        for i in 0..3 {
            b[i] += dt * p[i];
        }
        excess = excess.max(norm(&b) - r);
        if reproject {
            set.reproject(&mut b);
            inside &= set.f(&b) <= 0.0 && dot(&b, &b) <= r * r;
        }
    }
    (excess, inside)
}

proptest! {
    #[test]
    fn ball_stays_invariant_under_projected_euler(
        d in nonzero3(1.0),
        frac in 0.0f64..1.0,
        a in prop::array::uniform3(-1.0f64..1.0),
        bb in prop::array::uniform3(-1.0f64..1.0),
        g in prop::array::uniform3(0.1f64..13.0),
        r in 0.01f64..2.0,
    ) {
        let b0 = scale(&d, frac * r / norm(&d));
        // ‖y‖ ≤ Y := ‖A‖ + ‖B‖; time scaled so that a run of 400 steps covers T = 2 with the
        // estimate able to cross the ball several times (Y·T ≥ 2r is not required: the
        // boundary is hit from any start when y points outwards long enough).
        let y_max = norm(&a) + norm(&bb);
        let a = scale(&a, r);
        let bb = scale(&bb, r);
        let y_max = y_max * r;
        let t_end = 2.0;
        for mode in MODES {
            let (_, inside) = run_ball(mode, r, b0, a, bb, g, t_end / 400.0, 400, true);
            prop_assert!(inside, "{:?}: left the ball after re-projection", mode);
            for steps in [400usize, 1600] {
                let dt = t_end / steps as f64;
                let (excess, _) = run_ball(mode, r, b0, a, bb, g, dt, steps, false);
                // The weighted correction Γβ̂(β̂ᵀy)/(β̂ᵀΓβ̂) is at most (γ_max/γ_min)‖y‖, so its
                // tangent update is bounded by (1 + γ_max/γ_min)‖y‖.
                let p_max = match mode {
                    ProjectionMode::Standard { weighted: true } => {
                        y_max * (1.0 + g.iter().cloned().fold(0.0, f64::max) / g.iter().cloned().fold(f64::MAX, f64::min))
                    }
                    _ => y_max,
                };
                let bound = dt * p_max + t_end * dt * p_max * p_max / r + 4.0 * EPS * r;
                prop_assert!(excess <= bound, "{:?}, dt {}: excess {:e} > {:e}", mode, dt, excess, bound);
            }
        }
    }

    #[test]
    fn box_stays_invariant_under_projected_euler(
        lo in prop::array::uniform3(-2.0f64..0.0),
        w in prop::array::uniform3(0.05f64..2.0),
        frac in prop::array::uniform3(0.0f64..1.0),
        a in prop::array::uniform3(-1.0f64..1.0),
        bb in prop::array::uniform3(-1.0f64..1.0),
        g in prop::array::uniform3(0.1f64..13.0),
    ) {
        let hi = [lo[0] + w[0], lo[1] + w[1], lo[2] + w[2]];
        let set = ConvexSet::Box { lo, hi };
        let t_end = 2.0;
        for mode in MODES {
            for (steps, reproject) in [(400usize, true), (400, false), (1600, false)] {
                let dt = t_end / steps as f64;
                let mut b = [lo[0] + frac[0] * w[0], lo[1] + frac[1] * w[1], lo[2] + frac[2] * w[2]];
                for k in 0..steps {
                    let th = 0.5 * k as f64 * dt;
                    let y: [f64; 3] = core::array::from_fn(|i| w[i] * (a[i] * th.cos() + bb[i] * th.sin()));
                    let (p, _) = set.project(mode, &b, &g, y);
                    for i in 0..3 {
                        b[i] += dt * p[i];
                        // Per component: one step of overshoot at most, no growth afterwards
                        // (on or beyond a face the outward component is removed entirely:
                        // f_ε reaches 1 at the face and is clamped there, N2).
                        let ex = (lo[i] - b[i]).max(b[i] - hi[i]);
                        prop_assert!(ex <= dt * w[i] * 2.0 + 4.0 * EPS * (1.0 + hi[i].abs() + lo[i].abs()),
                            "{:?} dt {} comp {}: excess {:e}", mode, dt, i, ex);
                    }
                    if reproject {
                        set.reproject(&mut b);
                        prop_assert!(set.f(&b) <= 0.0);
                        for i in 0..3 {
                            prop_assert!(b[i] >= lo[i] && b[i] <= hi[i]);
                        }
                    }
                }
            }
        }
    }
}

/// The smooth correction, for a Lipschitz check; returns Proj(β̂, y).
fn smooth(set: &ConvexSet<3>, eps: f64, b: &[f64; 3], y: &[f64; 3]) -> [f64; 3] {
    set.project(ProjectionMode::Smooth { eps }, b, &[1.0; 3], *y)
        .0
}

proptest! {
    #[test]
    fn smooth_projection_is_lipschitz_in_the_estimate(
        d in nonzero3(1.0),
        t in 0.0f64..1.0,
        delta in prop::array::uniform3(-0.01f64..0.01),
        y in prop::array::uniform3(-5.0f64..5.0),
        eps in 0.05f64..0.5,
        r in 0.01f64..2.0,
    ) {
        let set = ConvexSet::Ball { radius: r };
        // Annulus [ρ₀, r] with ρ₀ = 0.95·r/√(1+ε) (the layer starts at r/√(1+ε)).
        let rho0 = 0.95 * r / (1.0 + eps).sqrt();
        let ra = rho0 + t * (r - rho0) * 0.999;
        let a = scale(&d, ra / norm(&d));
        let mut bpt = [a[0] + delta[0] * r, a[1] + delta[1] * r, a[2] + delta[2] * r];
        // Keep b inside the annulus too (pull it radially if the step left it).
        let nb = norm(&bpt);
        if nb > r {
            bpt = scale(&bpt, r / nb);
        }
        prop_assume!(norm(&bpt) >= rho0);
        // Segment stays in ‖·‖ ≥ ρ = ρ₀ − ‖a − b‖ (triangle inequality) and ≤ r (convexity).
        let dist = norm(&sub(&a, &bpt));
        let rho = rho0 - dist;
        let l = norm(&y) * (2.0 * (1.0 + eps) / (eps * r) + 2.0 / rho);
        let pa = smooth(&set, eps, &a, &y);
        let pb = smooth(&set, eps, &bpt, &y);
        let gap = norm(&sub(&pa, &pb));
        prop_assert!(gap <= l * dist * (1.0 + 1e-9) + 64.0 * EPS * norm(&y), "gap {:e} > L·d = {:e}", gap, l * dist);
    }

    #[test]
    fn smooth_box_projection_is_lipschitz(
        lo in -2.0f64..0.0,
        w in 0.05f64..2.0,
        s in -1.0f64..1.0,
        ds in -0.01f64..0.01,
        y in -5.0f64..5.0,
        eps in 0.05f64..0.5,
    ) {
        let hi = lo + 2.0 * w;
        let set = ConvexSet::Box { lo: [lo], hi: [hi] };
        let c = lo + w;
        let a = c + s * w;
        let b = (c + (s + ds) * w).clamp(lo, hi);
        let mode = ProjectionMode::Smooth { eps };
        let pa = set.project(mode, &[a], &[1.0], [y]).0[0];
        let pb = set.project(mode, &[b], &[1.0], [y]).0[0];
        // 1-D: the correction is f⁺(s)·y on the outward side, with |df/dβ| = 2(1+ε)|s|/(εw)
        // ≤ 2(1+ε)/(εw) inside the box.
        let l = y.abs() * 2.0 * (1.0 + eps) / (eps * w);
        prop_assert!((pa - pb).abs() <= l * (a - b).abs() * (1.0 + 1e-9) + 64.0 * EPS * y.abs() * (1.0 + c.abs() / w));
    }
}

#[test]
fn standard_projection_is_not_lipschitz_so_the_bound_has_teeth() {
    // Just inside and just outside the unit sphere, outward y: Standard jumps by the whole
    // radial component, the smooth operator does not.
    let set = ConvexSet::Ball { radius: 1.0 };
    let y = [1.0, 0.0, 0.0];
    let a = [1.0 - 1e-9, 0.0, 0.0];
    let b = on_sphere(&[1.0, 0.0, 0.0], 1.0);
    let std = ProjectionMode::Standard { weighted: false };
    let jump = norm(&sub(
        &set.project(std, &a, &[1.0; 3], y).0,
        &set.project(std, &b, &[1.0; 3], y).0,
    ));
    let l = 2.0 * 1.1 / 0.1 + 2.0 / 0.9;
    assert!(jump > 1e3 * l * norm(&sub(&a, &b)), "jump {jump}");
    let s = norm(&sub(&smooth(&set, 0.1, &a, &y), &smooth(&set, 0.1, &b, &y)));
    assert!(s <= l * norm(&sub(&a, &b)) * (1.0 + 1e-6) + 1e-15);
}

proptest! {
    #[test]
    fn reprojection_returns_the_nearest_point(
        x in prop::array::uniform3(-5.0f64..5.0),
        qs in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 16),
        r in 0.005f64..2.0,
        lo in prop::array::uniform3(-2.0f64..0.0),
        w in prop::array::uniform3(0.05f64..2.0),
    ) {
        // Ball.
        let ball = ConvexSet::Ball { radius: r };
        let mut p = x;
        let moved = ball.reproject(&mut p);
        let n = norm(&x);
        prop_assert_eq!(moved, dot(&x, &x) > r * r);
        if moved {
            let want = scale(&x, r / n);
            for i in 0..3 {
                prop_assert!((p[i] - want[i]).abs() <= 4.0 * EPS * r, "{:?} vs {:?}", p, want);
            }
        } else {
            prop_assert_eq!(p, x);
        }
        prop_assert!(dot(&p, &p) <= r * r && ball.f(&p) <= 0.0);
        for q in &qs {
            // A random point of the ball.
            let q = scale(q, r / 3f64.sqrt());
            prop_assert!(norm(&sub(&x, &p)) <= norm(&sub(&x, &q)) + 4.0 * EPS * (n + r));
        }
        // Box.
        let hi = [lo[0] + w[0], lo[1] + w[1], lo[2] + w[2]];
        let bx = ConvexSet::Box { lo, hi };
        let mut p = x;
        let moved = bx.reproject(&mut p);
        let want: [f64; 3] = core::array::from_fn(|i| x[i].max(lo[i]).min(hi[i]));
        prop_assert_eq!(p, want);
        prop_assert_eq!(moved, want != x);
        prop_assert!(bx.f(&p) <= 0.0);
        for q in &qs {
            let q: [f64; 3] = core::array::from_fn(|i| lo[i] + 0.5 * (q[i] + 1.0) * w[i]);
            prop_assert!(norm(&sub(&x, &p)) <= norm(&sub(&x, &q)) + 4.0 * EPS * 10.0);
        }
    }
}

#[test]
fn box_standard_projection_zeroes_outward_components_only() {
    let set = ConvexSet::Box {
        lo: [0.0, -1.0, 0.0],
        hi: [2.0, 1.0, 5.0],
    };
    let mode = ProjectionMode::Standard { weighted: false };
    // At the upper bound of component 0 and the lower bound of component 1.
    let b = [2.0, -1.0, 2.5];
    let (p, act) = set.project(mode, &b, &[1.0; 3], [3.0, -4.0, 7.0]);
    assert!(act);
    assert_eq!(p, [0.0, 0.0, 7.0]);
    // Inward components are untouched.
    assert_eq!(
        set.project(mode, &b, &[1.0; 3], [-3.0, 4.0, 7.0]),
        ([-3.0, 4.0, 7.0], false)
    );
    // Interior: untouched.
    assert_eq!(
        set.project(mode, &[1.0, 0.0, 2.5], &[1.0; 3], [3.0, -4.0, 7.0]),
        ([3.0, -4.0, 7.0], false)
    );
}

#[test]
fn invariance_bound_has_teeth() {
    // The same Euler run with the projection switched off leaves the ball by far more than the
    // discretisation bound used above, so that bound is not vacuous.
    let (r, dt, steps) = (1.0, 2.0 / 400.0, 400);
    let a = [1.0, 0.5, 0.0];
    let b = [0.0, 0.0, 0.7];
    let bound = dt * 2.0 + 2.0 * dt * 4.0 / r;
    let (off, _) = run_ball(
        ProjectionMode::Off,
        r,
        [0.0; 3],
        a,
        b,
        [1.0; 3],
        dt,
        steps,
        false,
    );
    let (std, _) = run_ball(
        ProjectionMode::Standard { weighted: false },
        r,
        [0.0; 3],
        a,
        b,
        [1.0; 3],
        dt,
        steps,
        false,
    );
    assert!(off > 10.0 * bound, "off: {off}");
    assert!(std <= bound, "standard: {std}");
}
