//! Small numerical helpers shared by the model and the controllers.
//!
//! Everything here is `no_std` (via [`libm`]) and total: no helper panics or returns a
//! non-finite value for finite inputs, which is what lets the controllers promise a finite
//! command for every finite measurement.

/// Signum with `sgn(0) = 0` (spec §2.3, implementation notes), unlike `f64::signum`, which
/// returns ±1 for ±0 and would give the DI term a spurious push when an estimate is exact.
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Clamp `x` to `[lo, hi]`; a NaN input maps to the midpoint so that it can never escape.
#[inline]
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        0.5 * (lo + hi)
    } else if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// `asin` of an argument clipped to `[-1, 1]`, with a flag telling whether it was clipped.
///
/// Every `asin` in the controllers goes through this: a commanded acceleration beyond the
/// thrust available would otherwise give NaN.
#[inline]
pub fn asin_clipped(x: f64) -> (f64, bool) {
    let c = clamp(x, -1.0, 1.0);
    (libm::asin(c), c != x)
}

/// Euclidean dot product of two equal-length slices.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Squared Euclidean norm.
#[inline]
pub fn norm2(a: &[f64]) -> f64 {
    dot(a, a)
}

/// Euclidean norm.
#[inline]
pub fn norm(a: &[f64]) -> f64 {
    libm::sqrt(norm2(a))
}

/// True when every element is finite.
///
/// A non-short-circuiting AND over the whole slice: the hot path checks up to 76 values per
/// evaluation and almost never finds a bad one, so a branch-free reduction (which the
/// compiler vectorises) is cheaper than an early exit per element.
#[inline]
pub fn all_finite(a: &[f64]) -> bool {
    a.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// Sine and cosine of one angle.
#[inline]
pub fn sincos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
