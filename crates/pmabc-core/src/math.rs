//! Small numerical helpers shared by the model and the controllers.
//!
//! Everything here is `no_std` (via [`libm`]) and total: no helper panics or returns a
//! non-finite value for finite inputs, which is what lets the controllers promise a finite
//! command for every finite measurement.

use crate::lanes::Real;

/// Signum with `sgn(0) = 0` (spec §2.3, implementation notes), unlike `f64::signum`, which
/// returns ±1 for ±0 and would give the DI term a spurious push when an estimate is exact.
#[inline]
pub fn sgn<T: Real>(x: T) -> T {
    let zero = T::splat(0.0);
    T::select(
        x.gt(zero),
        T::splat(1.0),
        T::select(x.lt(zero), T::splat(-1.0), zero),
    )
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
    sqrt(norm2(a))
}

/// The correctly rounded square root (IEEE 754), as the CPU's square-root instruction gives it.
///
/// On x86_64 this goes through the `core::arch` intrinsic rather than `libm::sqrt`, which
/// emits `sqrtsd` from inline assembly: the compiler cannot re-encode assembly, so in a build
/// for AVX (`-C target-cpu=x86-64-v3` or `native`) that legacy-SSE instruction meets dirty
/// upper vector state and pays the SSE/AVX transition penalty at every call. Measured on the
/// project's machine (docs/performance.md, 15 December, session 5): it made an AVX2 build of
/// the closed-loop step about 2x slower than the SSE2 build (0.34–0.48 s against 0.16 s
/// for 200,000 S1 steps), with the samples on the instructions
/// after each `sqrtsd` in Ω_Φ's mixer inverse. The intrinsic lets the compiler encode it as
/// `vsqrtsd` there. Both are the IEEE square root, so the value is bit for bit the same.
///
/// ```
/// // The correctly rounded √2 (IEEE 754 requires it of every square root).
/// assert_eq!(pmabc_core::math::sqrt(2.0), 1.4142135623730951);
/// assert_eq!(pmabc_core::math::sqrt(2.0), libm::sqrt(2.0));
/// assert_eq!(pmabc_core::math::sqrt(-0.0).to_bits(), (-0.0f64).to_bits());
/// assert!(pmabc_core::math::sqrt(-1.0).is_nan());
/// ```
#[inline]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_pd};
        // SAFETY: the three intrinsics need SSE2, which the `cfg` above guarantees is enabled
        // for the whole build (it is part of the x86_64 baseline); they only move and compute
        // register values, with no memory access.
        unsafe { _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x))) }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        libm::sqrt(x)
    }
}

/// True when every element is finite.
///
/// Branch-free: the hot path checks up to 92 values per evaluation and almost never finds a
/// bad one, so a reduction over the whole slice is cheaper than an early exit per element.
/// v − v is +0 for every finite v and NaN for ±∞ and NaN (IEEE 754: ∞ − ∞ is invalid), and a
/// NaN survives every later addition, so the sum of the differences is 0 exactly when every
/// element is finite (no term is ever ±∞, so the sum cannot overflow). Two partial sums over
/// adjacent pairs map onto one SSE2 register (one `subpd` and one `addpd` per two values;
/// the `is_finite` fold it replaces compared each value's magnitude one by one, and four
/// partial sums cost shuffles in an SSE2 build; in the native AVX-512 build, eight partial
/// sums measured no faster, 15 December).
///
/// ```
/// use pmabc_core::math::all_finite;
/// assert!(all_finite(&[0.0; 13]));
/// assert!(all_finite(&[f64::MAX, -f64::MAX, f64::MIN_POSITIVE]));
/// for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
///     for i in 0..13 {
///         let mut a = [1.0; 13];
///         a[i] = bad;
///         assert!(!all_finite(&a));
///     }
/// }
/// ```
#[inline]
#[allow(clippy::eq_op)] // v − v is the test itself (+0 when finite, NaN otherwise), not a typo
pub fn all_finite(a: &[f64]) -> bool {
    let mut acc = [0.0f64; 2];
    let mut pairs = a.chunks_exact(2);
    for c in &mut pairs {
        acc[0] += c[0] - c[0];
        acc[1] += c[1] - c[1];
    }
    for v in pairs.remainder() {
        acc[0] += v - v;
    }
    acc[0] + acc[1] == 0.0
}

/// Sine and cosine of one angle.
#[inline]
pub fn sincos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn all_finite_finds_every_non_finite_value_at_every_position() {
        // Finiteness by definition (IEEE 754 classes), for every length up to 9 (both
        // remainders of the two-lane loop) and every position of the bad value.
        assert!(all_finite(&[]));
        for n in 1..=9 {
            let ok = [
                f64::MAX,
                -f64::MAX,
                f64::MIN_POSITIVE,
                5e-324,
                -0.0,
                1.0,
                0.0,
                3.0,
                -7.5,
            ];
            assert!(all_finite(&ok[..n]), "finite slice of length {n}");
            for i in 0..n {
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN] {
                    let mut v = ok;
                    v[i] = bad;
                    assert!(!all_finite(&v[..n]), "{bad} at {i} of {n}");
                }
            }
        }
    }
}
