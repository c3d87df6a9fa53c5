//! Integrators over stack arrays: fixed-step classical RK4 (the simulator's scheme, spec §4.7)
//! and an adaptive Dormand–Prince 5(4) used to verify RK4's accuracy. No heap in the step loop.

/// A system ẋ = f(t, x) of N states.
pub trait System<const N: usize> {
    /// The right-hand side at (t, x).
    fn rhs(&mut self, t: f64, x: &[f64; N]) -> [f64; N];
    /// The right-hand side at (t, x) written into `dx` (what the integrators call; override
    /// it to avoid returning N states by value).
    #[inline]
    fn rhs_into(&mut self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        *dx = self.rhs(t, x);
    }
}

/// `o = x + a·k`, element by element.
#[inline(always)]
fn axpy_into<const N: usize>(o: &mut [f64; N], x: &[f64; N], a: f64, k: &[f64; N]) {
    for i in 0..N {
        o[i] = x[i] + a * k[i];
    }
}

/// One classical RK4 step from (t, x) with step h, given the first stage k1 = f(t, x)
/// (so that a caller that already evaluated f at the step's start, e.g. for logging, does not
/// pay for it twice).
#[inline]
pub fn rk4_step_with_k1<S: System<N>, const N: usize>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    k1: &[f64; N],
) -> [f64; N] {
    let mut o = [0.0; N];
    rk4_step_with_k1_into(sys, t, x, h, k1, &mut o);
    o
}

/// [`rk4_step_with_k1`] writing the new state into `out`: the stages live in two stack
/// buffers and no N-state array is returned by value (bit-identical to the by-value form:
/// the same operations in the same order).
#[inline]
pub fn rk4_step_with_k1_into<S: System<N>, const N: usize>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    k1: &[f64; N],
    out: &mut [f64; N],
) {
    let th = t + 0.5 * h;
    // acc = k1 + 2(k2 + k3) + k4 is accumulated as k1 + 2·(k2 + k3) + k4 in this order:
    // ksum holds k2 + k3 until k4 is known. y starts as the stage-2 point itself, k2 is
    // written straight into ksum, and k3 and k4 into `out` (read element by element before
    // the final write), so no stage buffer is zero-filled or copied.
    let a = 0.5 * h;
    let mut y: [f64; N] = core::array::from_fn(|i| x[i] + a * k1[i]);
    let mut ksum = [0.0; N];
    sys.rhs_into(th, &y, &mut ksum); // k2
    axpy_into(&mut y, x, 0.5 * h, &ksum);
    sys.rhs_into(th, &y, out); // k3
    for i in 0..N {
        ksum[i] += out[i];
    }
    axpy_into(&mut y, x, h, out);
    sys.rhs_into(t + h, &y, out); // k4
    let h6 = h / 6.0;
    for i in 0..N {
        out[i] = x[i] + h6 * (k1[i] + 2.0 * ksum[i] + out[i]);
    }
}

/// One classical RK4 step from (t, x) with step h.
#[inline]
pub fn rk4_step<S: System<N>, const N: usize>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k1 = sys.rhs(t, x);
    rk4_step_with_k1(sys, t, x, h, &k1)
}

/// Adaptive Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving
/// ODEs I*, Table 5.2) with the standard error norm and step-size control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Current step-size guess [s] (kept between calls).
    pub h: f64,
    /// Smallest step before giving up [s].
    pub h_min: f64,
    /// Accepted steps so far.
    pub accepted: u64,
    /// Rejected steps so far.
    pub rejected: u64,
}

/// Dormand–Prince failed to reach the end of an interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DopriError {
    /// Time reached [s].
    pub t: f64,
    /// Step size at failure [s].
    pub h: f64,
}

impl Dopri5 {
    /// New integrator with tolerances and an initial step guess.
    pub fn new(rtol: f64, atol: f64, h0: f64) -> Self {
        Self {
            rtol,
            atol,
            h: h0,
            h_min: 1e-14,
            accepted: 0,
            rejected: 0,
        }
    }

    /// Integrate from (t0, x0) to t1 exactly (the last step is shortened to land on t1).
    pub fn integrate<S: System<N>, const N: usize>(
        &mut self,
        sys: &mut S,
        t0: f64,
        x0: &[f64; N],
        t1: f64,
    ) -> Result<[f64; N], DopriError> {
        const C2: f64 = 1.0 / 5.0;
        const C3: f64 = 3.0 / 10.0;
        const C4: f64 = 4.0 / 5.0;
        const C5: f64 = 8.0 / 9.0;
        const A21: f64 = 1.0 / 5.0;
        const A31: f64 = 3.0 / 40.0;
        const A32: f64 = 9.0 / 40.0;
        const A41: f64 = 44.0 / 45.0;
        const A42: f64 = -56.0 / 15.0;
        const A43: f64 = 32.0 / 9.0;
        const A51: f64 = 19372.0 / 6561.0;
        const A52: f64 = -25360.0 / 2187.0;
        const A53: f64 = 64448.0 / 6561.0;
        const A54: f64 = -212.0 / 729.0;
        const A61: f64 = 9017.0 / 3168.0;
        const A62: f64 = -355.0 / 33.0;
        const A63: f64 = 46732.0 / 5247.0;
        const A64: f64 = 49.0 / 176.0;
        const A65: f64 = -5103.0 / 18656.0;
        const B1: f64 = 35.0 / 384.0;
        const B3: f64 = 500.0 / 1113.0;
        const B4: f64 = 125.0 / 192.0;
        const B5: f64 = -2187.0 / 6784.0;
        const B6: f64 = 11.0 / 84.0;
        // Error coefficients: 5th-order weights minus the embedded 4th-order ones.
        const E1: f64 = 71.0 / 57600.0;
        const E3: f64 = -71.0 / 16695.0;
        const E4: f64 = 71.0 / 1920.0;
        const E5: f64 = -17253.0 / 339200.0;
        const E6: f64 = 22.0 / 525.0;
        const E7: f64 = -1.0 / 40.0;

        let mut t = t0;
        let mut x = *x0;
        let mut k1 = sys.rhs(t, &x);
        while t < t1 {
            let mut h = self.h.min(t1 - t);
            let last = h >= t1 - t;
            if last {
                h = t1 - t;
            }
            let mut y = x;
            for i in 0..N {
                y[i] = x[i] + h * A21 * k1[i];
            }
            let k2 = sys.rhs(t + C2 * h, &y);
            for i in 0..N {
                y[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            let k3 = sys.rhs(t + C3 * h, &y);
            for i in 0..N {
                y[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            let k4 = sys.rhs(t + C4 * h, &y);
            for i in 0..N {
                y[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            let k5 = sys.rhs(t + C5 * h, &y);
            for i in 0..N {
                y[i] = x[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let k6 = sys.rhs(t + h, &y);
            let mut x5 = x;
            for i in 0..N {
                x5[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
            }
            let t_new = if last { t1 } else { t + h };
            let k7 = sys.rhs(t_new, &x5);
            let mut err = 0.0;
            for i in 0..N {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = self.atol + self.rtol * x[i].abs().max(x5[i].abs());
                err += (e / sc) * (e / sc);
            }
            err = (err / N as f64).sqrt();
            if !err.is_finite() {
                err = 1e10;
            }
            // Standard controller: safety 0.9, growth clamped to [0.2, 5].
            let fac = if err == 0.0 {
                5.0
            } else {
                (0.9 * libm::pow(err, -0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                t = t_new;
                x = x5;
                k1 = k7;
                self.accepted += 1;
                if !last {
                    self.h = h * fac;
                }
            } else {
                self.rejected += 1;
                self.h = h * fac;
                if self.h < self.h_min {
                    return Err(DopriError { t, h: self.h });
                }
            }
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator plus a forced term: smooth, exact solution known.
    struct Osc;
    impl System<2> for Osc {
        fn rhs(&mut self, _t: f64, x: &[f64; 2]) -> [f64; 2] {
            [x[1], -x[0]]
        }
    }

    fn rk4_error(h: f64) -> f64 {
        let n = (2.0 / h).round() as usize;
        let mut x = [1.0, 0.0];
        for k in 0..n {
            x = rk4_step(&mut Osc, k as f64 * h, &x, h);
        }
        (x[0] - libm::cos(2.0))
            .abs()
            .max((x[1] + libm::sin(2.0)).abs())
    }

    #[test]
    fn rk4_is_fourth_order() {
        // Halving h divides the global error by 2⁴ = 16 (to within a few per cent in the
        // asymptotic range).
        let r = rk4_error(0.02) / rk4_error(0.01);
        assert!((r - 16.0).abs() < 0.5, "ratio {r}");
        let r2 = rk4_error(0.01) / rk4_error(0.005);
        assert!((r2 - 16.0).abs() < 0.5, "ratio {r2}");
    }

    #[test]
    fn dopri_meets_tolerance_on_oscillator() {
        let mut d = Dopri5::new(1e-10, 1e-12, 1e-3);
        let x = d.integrate(&mut Osc, 0.0, &[1.0, 0.0], 2.0).unwrap();
        assert!((x[0] - libm::cos(2.0)).abs() < 1e-8);
        assert!(d.accepted > 0);
    }
}
