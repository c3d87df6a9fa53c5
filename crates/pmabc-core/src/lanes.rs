//! Lane arithmetic: one code path for one flight (`f64`) and for L flights at once
//! ([`Lanes<L>`]), the route of issue 5 to more closed-loop steps per core in a sweep.
//!
//! A law written over `T: Real` does, in each lane of a `Lanes<L>`, exactly the IEEE 754
//! operations it does on an `f64`, in the same order: `+ − × ÷ √` are correctly rounded
//! elementwise, and the transcendental functions call [`libm`] lane by lane. So every lane is
//! bit for bit the scalar flight (up to the unspecified sign and payload of a NaN, and the
//! sign of a zero from `max`/`min` of +0 and −0, which IEEE 754 leaves open), which is what
//! the tests check. Branches on values become a
//! [`Real::select`] on a mask: for `f64` the mask is a `bool` and `select` is the `if` it
//! replaces; for lanes both sides are computed and each lane keeps its own.
//!
//! | Operation | `f64` | `Lanes<L>` |
//! |---|---|---|
//! | arithmetic, `sqrt`, `abs` | the instruction | the same instruction on each lane (vectorised) |
//! | comparisons | `bool` | [`LaneMask`], one `u64` per lane (all ones or zero) |
//! | `select(m, a, b)` | `if m { a } else { b }` | per-lane bitwise blend |
//! | `sin`, `cos`, `asin`, `atan2` | libm | libm per lane |

use crate::control::StatusFlags;
use core::fmt::Debug;
use core::ops::{
    Add, AddAssign, BitAnd, BitOr, BitOrAssign, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// Status flags, one set per lane: [`StatusFlags`] for one flight, [`LaneFlags`] for several.
pub trait Flags<M>: Copy + Debug + PartialEq + BitOr<Output = Self> + BitOrAssign {
    /// No flag in any lane.
    const NONE: Self;
    /// Raise `f` in the lanes where `m` is set.
    fn raise_where(&mut self, m: M, f: StatusFlags);
    /// Raise `f` in every lane.
    fn raise(&mut self, f: StatusFlags);
    /// The flags of lane `i`.
    fn lane(self, i: usize) -> StatusFlags;
}

impl Flags<bool> for StatusFlags {
    const NONE: Self = StatusFlags::NONE;
    #[inline]
    fn raise_where(&mut self, m: bool, f: StatusFlags) {
        self.set_if(m, f);
    }
    #[inline]
    fn raise(&mut self, f: StatusFlags) {
        *self |= f;
    }
    #[inline]
    fn lane(self, _i: usize) -> StatusFlags {
        self
    }
}

/// Per-lane [`StatusFlags`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneFlags<const L: usize>(pub [StatusFlags; L]);

impl<const L: usize> BitOr for LaneFlags<L> {
    type Output = Self;
    #[inline]
    fn bitor(self, o: Self) -> Self {
        LaneFlags(core::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl<const L: usize> BitOrAssign for LaneFlags<L> {
    #[inline]
    fn bitor_assign(&mut self, o: Self) {
        *self = *self | o;
    }
}

impl<const L: usize> Flags<LaneMask<L>> for LaneFlags<L> {
    const NONE: Self = LaneFlags([StatusFlags::NONE; L]);
    #[inline]
    fn raise_where(&mut self, m: LaneMask<L>, f: StatusFlags) {
        for i in 0..L {
            // The mask lane is all ones or zero, so its low 32 bits select f or nothing.
            self.0[i] |= StatusFlags(f.0 & m.0[i] as u32);
        }
    }
    #[inline]
    fn raise(&mut self, f: StatusFlags) {
        for v in self.0.iter_mut() {
            *v |= f;
        }
    }
    #[inline]
    fn lane(self, i: usize) -> StatusFlags {
        self.0[i]
    }
}

/// A mask of lanes: `bool` for one flight, [`LaneMask`] for several.
pub trait Mask:
    Copy + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// Every lane set to `b`.
    fn splat(b: bool) -> Self;
    /// True when some lane is set.
    fn any(self) -> bool;
    /// True when every lane is set.
    fn all(self) -> bool;
    /// Lane `i`.
    fn lane(self, i: usize) -> bool;
}

/// Real numbers, one per lane (see the module documentation).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The mask type of comparisons.
    type Mask: Mask;
    /// Status flags per lane.
    type Flags: Flags<Self::Mask>;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane `i` from `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> f64;
    /// `self < o` per lane (false when either is NaN, as IEEE 754 orders).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self > o` per lane.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self <= o` per lane.
    fn le(self, o: Self) -> Self::Mask;
    /// `self >= o` per lane.
    fn ge(self, o: Self) -> Self::Mask;
    /// `self != o` per lane (true when either is NaN).
    fn ne(self, o: Self) -> Self::Mask;
    /// `a` where `m` is set, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// |x| (clears the sign bit, as `f64::abs`).
    fn abs(self) -> Self;
    /// Correctly rounded √x (libm's `sqrt` is the IEEE operation).
    fn sqrt(self) -> Self;
    /// (sin x, cos x) by libm.
    fn sincos(self) -> (Self, Self);
    /// asin x by libm.
    fn asin(self) -> Self;
    /// atan2(self, x) by libm.
    fn atan2(self, x: Self) -> Self;
    /// NaN per lane.
    fn is_nan(self) -> Self::Mask;
    /// Finite per lane.
    fn is_finite(self) -> Self::Mask;

    /// `f64::max` per lane: the larger, and the other operand when one is NaN.
    #[inline]
    fn max(self, o: Self) -> Self {
        // f64::max: if self < o (false for NaN self... see below) take o; a NaN self yields o,
        // a NaN o yields self. `self < o || self is NaN` selects o.
        Self::select(self.lt(o) | self.is_nan(), o, self)
    }

    /// `f64::min` per lane: the smaller, and the other operand when one is NaN.
    #[inline]
    fn min(self, o: Self) -> Self {
        Self::select(self.gt(o) | self.is_nan(), o, self)
    }
}

impl Mask for bool {
    #[inline]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline]
    fn any(self) -> bool {
        self
    }
    #[inline]
    fn all(self) -> bool {
        self
    }
    #[inline]
    fn lane(self, _i: usize) -> bool {
        self
    }
}

impl Real for f64 {
    type Mask = bool;
    type Flags = StatusFlags;
    const LANES: usize = 1;
    #[inline]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        crate::math::sqrt(self)
    }
    #[inline]
    fn sincos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline]
    fn asin(self) -> Self {
        libm::asin(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    #[inline]
    fn is_nan(self) -> bool {
        self.is_nan()
    }
    #[inline]
    fn is_finite(self) -> bool {
        self.is_finite()
    }
    #[inline]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
}

/// A lane mask: each lane all ones (set) or zero, the layout of a SIMD comparison's result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneMask<const L: usize>(pub [u64; L]);

/// L flights' values of one quantity, operated on elementwise.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(64))]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Lanes<L> {
    #[inline]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Lanes(core::array::from_fn(|i| f(self.0[i])))
    }
    #[inline]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Lanes(core::array::from_fn(|i| f(self.0[i], o.0[i])))
    }
    #[inline]
    fn cmp(self, o: Self, f: impl Fn(f64, f64) -> bool) -> LaneMask<L> {
        LaneMask(core::array::from_fn(|i| {
            if f(self.0[i], o.0[i]) {
                u64::MAX
            } else {
                0
            }
        }))
    }
}

impl<const L: usize> Mask for LaneMask<L> {
    #[inline]
    fn splat(b: bool) -> Self {
        LaneMask([if b { u64::MAX } else { 0 }; L])
    }
    #[inline]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, m| a | m) != 0
    }
    #[inline]
    fn all(self) -> bool {
        self.0.iter().fold(u64::MAX, |a, m| a & m) != 0
    }
    #[inline]
    fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

impl<const L: usize> BitAnd for LaneMask<L> {
    type Output = Self;
    #[inline]
    fn bitand(self, o: Self) -> Self {
        LaneMask(core::array::from_fn(|i| self.0[i] & o.0[i]))
    }
}

impl<const L: usize> BitOr for LaneMask<L> {
    type Output = Self;
    #[inline]
    fn bitor(self, o: Self) -> Self {
        LaneMask(core::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl<const L: usize> Not for LaneMask<L> {
    type Output = Self;
    #[inline]
    fn not(self) -> Self {
        LaneMask(core::array::from_fn(|i| !self.0[i]))
    }
}

macro_rules! lane_binop {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const L: usize> $tra for Lanes<L> {
            #[inline]
            fn $fa(&mut self, o: Self) {
                *self = self.zip(o, |a, b| a $op b);
            }
        }
    };
}
lane_binop!(Add, add, AddAssign, add_assign, +);
lane_binop!(Sub, sub, SubAssign, sub_assign, -);
lane_binop!(Mul, mul, MulAssign, mul_assign, *);

impl<const L: usize> Div for Lanes<L> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const L: usize> Real for Lanes<L> {
    type Mask = LaneMask<L>;
    type Flags = LaneFlags<L>;
    const LANES: usize = L;
    #[inline]
    fn splat(v: f64) -> Self {
        Lanes([v; L])
    }
    #[inline]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Lanes(core::array::from_fn(f))
    }
    #[inline]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline]
    fn lt(self, o: Self) -> LaneMask<L> {
        self.cmp(o, |a, b| a < b)
    }
    #[inline]
    fn gt(self, o: Self) -> LaneMask<L> {
        self.cmp(o, |a, b| a > b)
    }
    #[inline]
    fn le(self, o: Self) -> LaneMask<L> {
        self.cmp(o, |a, b| a <= b)
    }
    #[inline]
    fn ge(self, o: Self) -> LaneMask<L> {
        self.cmp(o, |a, b| a >= b)
    }
    #[inline]
    fn ne(self, o: Self) -> LaneMask<L> {
        self.cmp(o, |a, b| a != b)
    }
    #[inline]
    fn select(m: LaneMask<L>, a: Self, b: Self) -> Self {
        // A bitwise blend, (a ∧ m) ∨ (b ∧ ¬m), which is how a vector unit selects: it copies
        // the chosen operand's bits, so −0, NaN payloads and all are kept exactly.
        Lanes(core::array::from_fn(|i| {
            f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]))
        }))
    }
    #[inline]
    fn abs(self) -> Self {
        self.map(libm::fabs)
    }
    #[inline]
    fn sqrt(self) -> Self {
        self.map(crate::math::sqrt)
    }
    #[inline]
    fn sincos(self) -> (Self, Self) {
        let mut s = [0.0; L];
        let mut c = [0.0; L];
        for i in 0..L {
            (s[i], c[i]) = libm::sincos(self.0[i]);
        }
        (Lanes(s), Lanes(c))
    }
    #[inline]
    fn asin(self) -> Self {
        self.map(libm::asin)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        self.zip(x, libm::atan2)
    }
    #[inline]
    fn is_nan(self) -> LaneMask<L> {
        self.cmp(self, |a, b| a != b)
    }
    #[inline]
    fn is_finite(self) -> LaneMask<L> {
        // v − v is +0 exactly for finite v (NaN for ±∞ and NaN), so `v − v == 0` is the test
        // without the magnitude comparison `f64::is_finite` makes (same result, vectorisable).
        #[allow(clippy::eq_op)]
        self.cmp(self, |a, _| a - a == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPECIALS: [f64; 10] = [
        0.0,
        -0.0,
        1.5,
        -2.25,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
    ];

    /// Equal bits, with every NaN equal to every NaN: a NaN's sign and payload are not
    /// specified for arithmetic results (x86 returns a negative quiet NaN, constant folding a
    /// positive one; Rust lets the compiler pick either), and nothing reads them. (A test
    /// that mapped every NaN to one bit pattern with a select was folded away by the
    /// optimiser, which may treat both sides of such a select as the same NaN.)
    fn same(a: f64, b: f64) -> bool {
        if a.is_nan() {
            b.is_nan()
        } else {
            a.to_bits() == b.to_bits()
        }
    }

    #[test]
    fn every_lane_operation_is_the_scalar_operation_bit_for_bit() {
        // Every ordered pair of special values, 8 lanes at a time.
        for &a in &SPECIALS {
            let x = Lanes::<10>(SPECIALS);
            let y = Lanes::<10>::splat(a);
            for i in 0..10 {
                let (p, q) = (SPECIALS[i], a);
                assert!(same((x + y).0[i], p + q), "(x + y).0[i] vs p + q");
                assert!(same((x - y).0[i], p - q), "(x - y).0[i] vs p - q");
                assert!(same((x * y).0[i], p * q), "(x * y).0[i] vs p * q");
                assert!(same((x / y).0[i], p / q), "(x / y).0[i] vs p / q");
                // f64::max/min may return either zero for (+0, −0) (IEEE 754 maxNum leaves it
                // open, and the optimiser picks per call site): compared as numbers there.
                let zeros = p == 0.0 && q == 0.0;
                let (mx, mn) = (Real::max(x, y).0[i], Real::min(x, y).0[i]);
                assert!(same(mx, p.max(q)) || (zeros && mx == 0.0), "max, lane {i}");
                assert!(same(mn, p.min(q)) || (zeros && mn == 0.0), "min, lane {i}");
                assert_eq!(x.lt(y).lane(i), p < q);
                assert_eq!(x.gt(y).lane(i), p > q);
                assert_eq!(x.le(y).lane(i), p <= q);
                assert_eq!(x.ge(y).lane(i), p >= q);
                assert_eq!(x.ne(y).lane(i), p != q);
                let m = x.lt(y);
                let s = Lanes::select(m, x, y).0[i];
                assert!(same(s, if p < q { p } else { q }), "select, lane {i}");
            }
            for i in 0..10 {
                let p = SPECIALS[i];
                assert!(same((-x).0[i], -p), "(-x).0[i] vs -p");
                assert!(same(x.abs().0[i], p.abs()), "x.abs().0[i] vs p.abs()");
                assert!(same(x.sqrt().0[i], p.sqrt()), "x.sqrt().0[i] vs p.sqrt()");
                assert_eq!(x.is_nan().lane(i), p.is_nan());
                assert_eq!(x.is_finite().lane(i), p.is_finite());
            }
        }
    }

    #[test]
    fn masks_reduce_like_booleans() {
        let m = Lanes::<4>([1.0, 2.0, 3.0, 4.0]).gt(Lanes::splat(2.5));
        assert!(m.any() && !m.all());
        assert!((m | !m).all());
        assert!(!(m & !m).any());
        assert!(LaneMask::<4>::splat(true).all());
    }
}
