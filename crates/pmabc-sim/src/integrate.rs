//! Integrators over stack arrays: fixed-step classical RK4 (the simulator's scheme, spec §4.7)
//! and an adaptive Dormand–Prince 5(4) used to verify RK4's accuracy. No heap in the step loop.
//!
//! # Dormand–Prince 5(4): the algorithm of [`Dopri5::integrate`]
//!
//! This section is the specification a second implementation follows (the independent
//! reference `tools/reference/pmabc_ref_dopri5.py` was written from it). Sources: Dormand &
//! Prince, "A family of embedded Runge–Kutta formulae", J. Comp. Appl. Math. 6 (1980);
//! Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I* (2nd ed., 1993),
//! "HNW" below: §II.4 for the step control, §II.5 Table 5.2 for the tableau.
//!
//! **Tableau** (HNW Table 5.2; 7 stages, FSAL: the 7th stage is the derivative at the new
//! point). Nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1);
//! a₂₁ = 1/5; a₃ = (3/40, 9/40); a₄ = (44/45, −56/15, 32/9);
//! a₅ = (19372/6561, −25360/2187, 64448/6561, −212/729);
//! a₆ = (9017/3168, −355/33, 46732/5247, 49/176, −5103/18656). The propagated solution is the
//! 5th-order one (local extrapolation), b = (35/384, 0, 500/1113, 125/192, −2187/6784, 11/84,
//! 0); the embedded 4th-order weights are b̂ = (5179/57600, 0, 7571/16695, 393/640,
//! −92097/339200, 187/2100, 1/40), used only through e = b − b̂ = (71/57600, 0, −71/16695,
//! 71/1920, −17253/339200, 22/525, −1/40).
//!
//! **One trial step** from (t, x) with step h, k₁ = f(t, x) known:
//! kᵢ = f(t + cᵢh, x + h·Σⱼ<ᵢ aᵢⱼkⱼ) for i = 2…6; x₅ = x + h·Σ bᵢkᵢ; t_new = t + h (but t₁
//! itself on the last step, below); k₇ = f(t_new, x₅) (the next step's k₁ if accepted);
//! the local error estimate ε = h·Σ eᵢkᵢ (i = 1…7).
//!
//! **Error norm** (HNW (4.10), (4.11)): with scᵢ = atol + rtol·max(|xᵢ|, |x₅ᵢ|), one scalar
//! atol and rtol for every component, err = √((1/N)·Σᵢ (εᵢ/scᵢ)²) over **all N components**
//! of the state. In the runner N = `N_CL` = 48: components that are identically 0 with
//! derivative 0 (controller slots a law does not use, rotor slots without rotor dynamics)
//! contribute 0 to the sum but count in N, so they lower err by √(used/48) compared with a
//! norm over the used components only. A non-finite err (a NaN or ∞ in some stage) is
//! replaced by 1e10: a certain rejection with the smallest step factor, so that a step that
//! left the domain of f is retried shorter and the failure rule below ends a hopeless case.
//!
//! **Acceptance**: the step is accepted iff err ≤ 1 (the tolerance is met, HNW §II.4).
//!
//! **Step factor** (HNW (4.13)): fac = clamp(0.9·err^(−1/5), 0.2, 5), and fac = 5 when
//! err = 0 exactly. Why these constants: the exponent 1/5 = 1/(q + 1) with q = 4, the order
//! of the embedded error estimate, because the estimated local error scales as h^(q+1); the
//! safety factor 0.9 is one of HNW's listed choices (0.8, 0.9, …) and aims the next step at
//! 90 % of the step that would meet the tolerance exactly, so that the next err lands near
//! 0.9⁵ ≈ 0.59 rather than on the threshold 1; facmin = 0.2 bounds the cut of one rejection
//! (a stage that met a kink or a NaN is not allowed to shrink h by 10⁴ at once); facmax = 5
//! is the top of HNW's recommended range 1.5…5 (Hairer's DOPRI5 code uses 10), limiting how
//! fast h grows over smooth stretches. No PI (Lund-stabilised) term, no extra growth limit
//! after a rejection (HNW advise facmax = 1 there; here a step accepted right after a
//! rejection may grow by up to 5×, which costs at most another rejection).
//!
//! **Step-size guess** `Dopri5::h` persists between calls and between steps: the next trial
//! step is h = min(`self.h`, t₁ − t). After an accepted step `self.h` = h·fac, except after
//! the **last** step of a call, which leaves `self.h` unchanged (a step shortened to hit t₁
//! says nothing about the step the problem allows). After a rejected step (last or not)
//! `self.h` = h·fac < 0.9·h and the step is retried from the same (t, x, k₁). So accepted
//! steps never shrink the guess below 0.9·h, and the guess may exceed t₁ − t (it is then cut
//! to the remainder). There is no HNW-style automatic first-step estimate: the first guess is
//! the constructor's `h0` (the runner passes dt).
//!
//! **Last-step shortening**: a trial step is the last one iff `self.h` ≥ t₁ − t; then
//! h = t₁ − t and, if accepted, t becomes exactly t₁ (not t + h), so a call always ends on
//! t₁ bit for bit and never steps past it. No stretching: a guess just below the remainder
//! leaves a tiny final step (it costs 7 evaluations and is accepted with err ≈ 0).
//!
//! **Failure rule**: after a rejection, if the new guess `self.h` < `h_min`, the call returns
//! [`DopriError`] with the time reached and that guess; the partial progress of the call is
//! not returned (`self.h` keeps the failed guess; the counters count every trial). Only
//! rejections are tested: accepted steps shrink h by at most 0.9 and a shortened last step
//! may legitimately be shorter than `h_min`. A call entered with a guess that is not > 0
//! (0, negative or NaN, which could never advance t) returns [`DopriError`] at t₀ at once,
//! before any evaluation.
//!
//! **Per call**: k₁ = f(t₀, x₀) is evaluated afresh at the start of every call (FSAL reuse
//! happens only between steps of one call), so a call costs 1 + 6·(trial steps)
//! evaluations. `accepted` and `rejected` count trial steps over the integrator's life.
//!
//! # How the runner drives it (crate::runner)
//!
//! With `integrator = { kind = "dopri5", rtol, atol }` the runner makes **one** `Dopri5` for
//! the run, with `h0 = dt` and `h_min` = `runner::DOPRI_MIN_STEP`·dt = 1e-4·dt, and calls
//! `integrate` once per step interval [t_k, t_{k+1}], t_k = k·dt from the integer k (so the
//! guess carries over from interval to interval). Everything the RK4 mode holds over a step is
//! held over the whole interval and all its substeps alike: the payload mass of step k (events
//! act from step ⌈t_e/dt⌉, i.e. only at interval boundaries), the fire-control hold decided at
//! t_k, the wind sample and the sensors' offsets, held measurement and latched command of step
//! k. Time-dependent inputs (references, the (45) sinusoid, recoil pulses, force/torque
//! injections) are evaluated at each stage time, as in RK4, so their edges may fall inside a
//! substep, where the error estimate sees them (and rejects as needed). The control law is
//! part of the ODE and is evaluated at every stage. After each interval the law's post-step
//! hook (discrete re-projection, spec §2.4) is applied to the interval's end state and the
//! state checks run at t_{k+1}; logs and metrics see the state at t_k and the closed loop
//! evaluated there, i.e. only the dt grid, never the substeps. A `DopriError` stops the run
//! with `ExitStatus::IntegratorFailure { t: t_k }` (the interval's start), the last row logged
//! being t_k's.
//!
//! Consequence of the guess rule: the guess starts at dt and an accepted last step does not
//! change it, so as long as every interval's single step of h = dt passes (err ≤ 1) the run is
//! a fixed-step 5th-order Dormand–Prince at dt; substeps appear only after a rejection, and
//! the guess they grow (up to 5× per accepted step, possibly beyond dt) is then kept for the
//! next intervals, whose steps are cut to dt.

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

/// [`rk4_step_with_k1`] writing the new state into `out`: `out` starts as a copy of `x` and
/// takes the step in place ([`rk4_step_with_k1_in_place`], the one implementation), so it is
/// bit-identical to it and to the by-value form.
#[inline]
pub fn rk4_step_with_k1_into<S: System<N>, const N: usize>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    k1: &[f64; N],
    out: &mut [f64; N],
) {
    *out = *x;
    let mut scratch = [0.0; N];
    rk4_step_with_k1_in_place(sys, t, out, h, k1, &mut scratch);
}

/// One RK4 step from (t, x) with the given k1 = f(t, x), overwriting `x` with the new state;
/// `scratch` holds a stage (its contents on entry do not matter). For a step loop that does
/// not need the old state after the step: no new state is copied back into `x` (x is read
/// element by element before its element is written).
#[inline]
pub fn rk4_step_with_k1_in_place<S: System<N>, const N: usize>(
    sys: &mut S,
    t: f64,
    x: &mut [f64; N],
    h: f64,
    k1: &[f64; N],
    scratch: &mut [f64; N],
) {
    let th = t + 0.5 * h;
    // acc = k1 + 2(k2 + k3) + k4 is accumulated as k1 + 2·(k2 + k3) + k4 in this order:
    // ksum holds k2 + k3 until k4 is known. y starts as the stage-2 point itself, k2 is
    // written straight into ksum, and k3 and k4 into `scratch`, so no stage buffer is
    // zero-filled or copied.
    let a = 0.5 * h;
    let mut y: [f64; N] = core::array::from_fn(|i| x[i] + a * k1[i]);
    let mut ksum = [0.0; N];
    sys.rhs_into(th, &y, &mut ksum); // k2
    axpy_into(&mut y, x, 0.5 * h, &ksum);
    sys.rhs_into(th, &y, scratch); // k3
    for i in 0..N {
        ksum[i] += scratch[i];
    }
    axpy_into(&mut y, x, h, scratch);
    sys.rhs_into(t + h, &y, scratch); // k4
    let h6 = h / 6.0;
    for i in 0..N {
        x[i] += h6 * (k1[i] + 2.0 * ksum[i] + scratch[i]);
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
/// ODEs I*, Table 5.2) with the error norm HNW (4.11) and the step control HNW (4.13):
/// fac = clamp(0.9·err^(−1/5), 0.2, 5), accept iff err ≤ 1 (the module docs give every rule).
///
/// ```
/// use pmabc_sim::integrate::{Dopri5, System};
/// struct Decay;
/// impl System<1> for Decay {
///     fn rhs(&mut self, _t: f64, x: &[f64; 1]) -> [f64; 1] {
///         [-x[0]]
///     }
/// }
/// let mut d = Dopri5::new(1e-10, 1e-12, 0.1);
/// let x = d.integrate(&mut Decay, 0.0, &[1.0], 1.0).unwrap();
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Current step-size guess \[s\]: the next trial step is min(h, t₁ − t); kept between
    /// steps and between calls, updated to h·fac after every rejected step and every accepted
    /// step except a call's last (module docs).
    pub h: f64,
    /// Smallest step guess after a rejection before giving up \[s\] (default 1e-14 s from
    /// [`Dopri5::new`]; the runner sets 1e-4·dt).
    pub h_min: f64,
    /// Accepted trial steps so far.
    pub accepted: u64,
    /// Rejected trial steps so far.
    pub rejected: u64,
}

/// Dormand–Prince failed to reach the end of an interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DopriError {
    /// Time reached \[s\].
    pub t: f64,
    /// Step size at failure \[s\].
    pub h: f64,
}

impl Dopri5 {
    /// New integrator with tolerances rtol \[1\] and atol [state units] and an initial step
    /// guess h0 \[s\] (> 0, or `integrate` fails at once; rtol and atol are not validated
    /// here: the scenario checks rtol ∈ (0, 1), atol > 0, and the runner passes h0 = dt > 0);
    /// `h_min` = 1e-14 s, counters at 0.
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

    /// Integrate from (t0, x0) to t1 exactly (the last step is shortened to land on t1),
    /// t1 > t0 (for t1 ≤ t0 it returns x0 after one evaluation; a guess `self.h` that is
    /// not > 0 is a [`DopriError`] at t0). Trial steps of
    /// min(`self.h`, t1 − t); accept iff err ≤ 1; the guess becomes h·fac after every
    /// rejection and every accepted step but the last; a rejection whose new guess is below
    /// `h_min` returns [`DopriError`]. The module docs give the tableau, the norm and the
    /// constants.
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

        // A guess that is not > 0 (0, negative, NaN) can never reach t1: with h = 0 every
        // step is accepted with err = 0 without moving t. Fail at once, as a guess below
        // h_min after a rejection does.
        if self.h.is_nan() || self.h <= 0.0 {
            return Err(DopriError { t: t0, h: self.h });
        }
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
            // HNW (4.13): safety 0.9, exponent 1/(q+1) = 1/5 for the 4th-order estimate,
            // the factor clamped to [0.2, 5] (module docs: why these constants).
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

    /// ẋ = x: one classical RK4 step multiplies x by the degree-4 Taylor polynomial of e^h.
    struct Growth;
    impl System<1> for Growth {
        fn rhs(&mut self, _t: f64, x: &[f64; 1]) -> [f64; 1] {
            [x[0]]
        }
    }

    #[test]
    fn rk4_in_place_takes_the_textbook_step_whatever_its_scratch_holds() {
        // By hand: for ẋ = x and h = 1/2, k1 = 1, k2 = 5/4, k3 = 21/16, k4 = 53/32, so
        // x₁ = 1 + (1/12)(1 + 5/2 + 21/8 + 53/32) = 1 + h + h²/2 + h³/6 + h⁴/24 = 211/128.
        let mut x = [1.0];
        let mut scratch = [f64::NAN];
        rk4_step_with_k1_in_place(&mut Growth, 0.0, &mut x, 0.5, &[1.0], &mut scratch);
        assert!((x[0] - 211.0 / 128.0).abs() < 1e-15, "{}", x[0]);
        // Over 200 oscillator steps of 0.01 s with the scratch NaN-filled before every step
        // (so its contents on entry cannot matter) the state follows (cos t, −sin t) to RK4's
        // global error, about h⁴·t/120 ≈ 2e-10 here.
        let mut b = [1.0, 0.0];
        for k in 0..200 {
            let t = k as f64 * 0.01;
            let k1 = Osc.rhs(t, &b);
            let mut scratch = [f64::NAN; 2];
            rk4_step_with_k1_in_place(&mut Osc, t, &mut b, 0.01, &k1, &mut scratch);
        }
        assert!(
            (b[0] - libm::cos(2.0)).abs() < 1e-9 && (b[1] + libm::sin(2.0)).abs() < 1e-9,
            "{b:?}"
        );
    }

    #[test]
    fn dopri_meets_tolerance_on_oscillator() {
        let mut d = Dopri5::new(1e-10, 1e-12, 1e-3);
        let x = d.integrate(&mut Osc, 0.0, &[1.0, 0.0], 2.0).unwrap();
        assert!((x[0] - libm::cos(2.0)).abs() < 1e-8);
        assert!(d.accepted > 0);
    }

    #[test]
    fn dopri_with_a_guess_that_cannot_advance_fails_instead_of_hanging() {
        // A guess h = 0 gives err = 0, an accepted step that does not move t and a new guess
        // 0·5 = 0: before the fix `integrate` looped for ever; a negative guess stepped
        // backwards. Like a guess below h_min after a rejection, it is a DopriError at t0.
        // Run in a thread so that a regression fails here (timeout) instead of hanging.
        for h0 in [0.0, -1e-3, f64::NAN] {
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let mut d = Dopri5::new(1e-10, 1e-12, h0);
                let _ = tx.send(d.integrate(&mut Osc, 0.0, &[1.0, 0.0], 1.0));
            });
            let r = rx
                .recv_timeout(std::time::Duration::from_secs(5))
                .unwrap_or_else(|_| panic!("h0 = {h0}: integrate did not return"));
            match r {
                Err(e) => assert_eq!(e.t, 0.0, "h0 = {h0}"),
                Ok(x) => panic!("h0 = {h0}: returned {x:?}"),
            }
        }
    }
}
