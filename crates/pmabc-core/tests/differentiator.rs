//! Levant's robust exact differentiator (`control::differentiator`, spec §6.3) against its
//! defining properties (Levant 1998, Theorem 2): from a wrong start it reaches the signal and
//! its derivative, and integrated with a step τ its derivative error is of order L·τ, so it
//! falls with the step, where a linear filter keeps its lag whatever the step.

use pmabc_core::control::differentiator::levant;

/// Integrate the differentiator with classical RK4 at step `tau` on f = sin(t) (|f̈| ≤ 1, so
/// L = 2 bounds it) from z₀ = 0.5, z₁ = 0 (both wrong: f(0) = 0, ḟ(0) = 1), and return the
/// largest |z₁ − cos t| on [5, 10] s.
fn worst_derivative_error(tau: f64) -> f64 {
    let l = 2.0;
    let rhs = |t: f64, z: [f64; 2]| {
        let (a, b) = levant(z[0], z[1], t.sin(), l);
        [a, b]
    };
    let mut z = [0.5, 0.0];
    let n = (10.0 / tau).round() as usize;
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let t = k as f64 * tau;
        let k1 = rhs(t, z);
        let k2 = rhs(
            t + tau / 2.0,
            [z[0] + tau / 2.0 * k1[0], z[1] + tau / 2.0 * k1[1]],
        );
        let k3 = rhs(
            t + tau / 2.0,
            [z[0] + tau / 2.0 * k2[0], z[1] + tau / 2.0 * k2[1]],
        );
        let k4 = rhs(t + tau, [z[0] + tau * k3[0], z[1] + tau * k3[1]]);
        for i in 0..2 {
            z[i] += tau / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let t1 = t + tau;
        if t1 >= 5.0 {
            worst = worst.max((z[1] - t1.cos()).abs());
        }
    }
    worst
}

#[test]
fn it_reaches_the_derivative_and_its_error_falls_with_the_step() {
    let coarse = worst_derivative_error(1e-3);
    let fine = worst_derivative_error(1e-4);
    eprintln!("worst |z1 - cos t| on [5, 10] s: {coarse:.3e} at 1e-3, {fine:.3e} at 1e-4");
    // Converged from the wrong start, to a few L·τ (L = 2): a linear filter of time constant
    // τ_f would lag cos t by ≈ τ_f whatever the step.
    assert!(coarse < 10.0 * 2.0 * 1e-3, "{coarse}");
    // Order L·τ: ten times smaller step, at least five times smaller error.
    assert!(fine < coarse / 5.0, "{fine} vs {coarse}");
}

#[test]
fn its_outputs_are_finite_and_signed_as_the_error() {
    for (z0, f) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 0.0), (1e300, -1e300)] {
        let (d0, d1) = levant(z0, 0.25, f, 50.0);
        assert!(d0.is_finite() && d1.is_finite());
        // The integral term pushes z₁ against the error (and not at all on the signal).
        let e: f64 = z0 - f;
        assert_eq!(
            d1,
            if e == 0.0 {
                0.0
            } else {
                -1.1 * 50.0 * e.signum()
            }
        );
    }
}
