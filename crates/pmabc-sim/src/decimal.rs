//! Decimal text of `f64` for the logs, fast: the same characters as Rust's `format!("{v}")`.
//!
//! A timeseries row holds 79 numbers, and formatting them through `core::fmt` (Grisu with
//! a Dragon fallback, then the padding machinery) cost ≈ 790 instructions per number, 29 % of
//! `pmabc run S1` (callgrind, 15 December). [`push_display`] takes the shortest round-trip
//! digits from the `zmij` crate (Schubfach; also the formatter under `serde_json`) and lays
//! them out as `Display` does: plain positional notation, never an exponent, no trailing
//! `.0`, `-0` for negative zero, `NaN`/`inf`/`-inf`. Shortest round-trip digits are unique
//! but for exact ties: when the value lies exactly halfway between two equally short
//! candidates (e.g. −1973730641628616.25, 17 digits either way), zmij rounds the last digit
//! to even and `core::fmt` rounds it up. A tie needs the value's exact decimal expansion to
//! end one digit after the candidates', so at most ~19 significant digits: `tie_possible`
//! flags the few doubles for which that can hold, and those go through `core::fmt`. `tests`
//! checks the output against `format!("{v}")` on random bit patterns and on the edge cases,
//! so logs stay byte-identical to what they were and a CSV re-read still gives the same `f64`
//! bit for bit.

/// Append the text of `v` to `out`, exactly as `format!("{v}")` writes it.
///
/// ```
/// let mut s = Vec::new();
/// pmabc_sim::decimal::push_display(&mut s, -2.5e-10);
/// assert_eq!(s, b"-0.00000000025");
/// ```
pub fn push_display(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    // Ties only arise where ≥ 16 digits are needed (a shorter candidate would be more than
    // half an ulp away at f64's 15.95-digit precision), so only such texts are checked.
    if s.len() >= 16 && tie_possible(v) {
        return push_fallback(out, v);
    }
    // An exponent, if any, is in the last five bytes (`e-324`, `e+07`, `e-7`).
    if !s[s.len().saturating_sub(5)..].contains(&b'e') {
        // Positional already (zmij's form for 1e-5 ≲ |v| < 1e16, a log's usual values),
        // with the same digits: only `Display`'s bare integers differ ("100", not "100.0").
        out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
        return;
    }
    push_exponent_form(out, s, v);
}

/// The rare path: zmij's `d.ddde±XX`, laid out positionally.
fn push_exponent_form(out: &mut Vec<u8>, s: &[u8], v: f64) {
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    // Split off the exponent (the caller found an `e`; anything else is not zmij's form).
    let exp = s.iter().rposition(|&c| c == b'e');
    let (Some(i), Some(exp)) = (exp, exp.and_then(|i| parse_exp(&s[i + 1..]))) else {
        // Not a form this function knows (a future zmij): the standard formatter is exact.
        return push_fallback(out, v);
    };
    let mant = &s[..i];
    let (int_part, frac_part) = match mant.iter().position(|&c| c == b'.') {
        Some(i) => (&mant[..i], &mant[i + 1..]),
        None => (mant, &[][..]),
    };
    // The significant digits d₁d₂…dₙ and `point`, the number of them before the decimal
    // point (value = 0.d₁d₂…dₙ × 10^point). 40 bytes hold any zmij mantissa (≤ 17
    // significant digits plus the zeros of its positional forms).
    let mut digits = [0u8; 40];
    let mut n = 0usize;
    let mut point = int_part.len() as i64 + exp;
    for &c in int_part.iter().chain(frac_part) {
        if !c.is_ascii_digit() || n == digits.len() {
            return push_fallback(out, v);
        }
        if n == 0 && c == b'0' {
            point -= 1; // a leading zero: one digit fewer before the point
            continue;
        }
        digits[n] = c;
        n += 1;
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    if neg {
        out.push(b'-');
    }
    if n == 0 {
        out.push(b'0'); // ±0: `Display` writes "0" and "-0"
        return;
    }
    let digits = &digits[..n];
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.resize(out.len() + (-point) as usize, b'0');
        out.extend_from_slice(digits);
    } else if point as usize >= n {
        out.extend_from_slice(digits);
        out.resize(out.len() + (point as usize - n), b'0');
    } else {
        let (a, b) = digits.split_at(point as usize);
        out.extend_from_slice(a);
        out.push(b'.');
        out.extend_from_slice(b);
    }
}

/// Whether the exact decimal expansion of `v` may have ≤ 19 significant digits, the
/// condition for a tie between two shortest candidates (conservative: `false` is certain).
///
/// `v = m·2^e` with `m` odd; for `e < 0` that is `m·5^(−e) / 10^(−e)`, whose significant
/// digits are those of `m·5^(−e)` (odd, so no trailing zero): at least
/// `(bits(m) − 1)·log₁₀2 + (−e)·log₁₀5` of them. For `e ≥ 0` the value is an integer, with
/// as many digits as its magnitude.
fn tie_possible(v: f64) -> bool {
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return false;
    }
    let tz = m.trailing_zeros();
    let (m, e) = (m >> tz, e + i64::from(tz));
    if e >= 0 {
        return v.abs() < 1e20;
    }
    let sig_bits = i64::from(64 - m.leading_zeros());
    (sig_bits - 1) as f64 * core::f64::consts::LOG10_2 + (-e) as f64 * 0.698_970_004_336_018_8
        <= 19.5
}

/// `±XX` or `XX` after the `e` (at most 4 digits: |exponent| ≤ 324 for f64).
fn parse_exp(s: &[u8]) -> Option<i64> {
    let (sign, digits) = match s.split_first()? {
        (b'-', rest) => (-1, rest),
        (b'+', rest) => (1, rest),
        _ => (1, s),
    };
    if digits.is_empty() || digits.len() > 4 {
        return None;
    }
    let mut e = 0i64;
    for &c in digits {
        if !c.is_ascii_digit() {
            return None;
        }
        e = e * 10 + i64::from(c - b'0');
    }
    Some(sign * e)
}

fn push_fallback(out: &mut Vec<u8>, v: f64) {
    use std::io::Write;
    // Writing to a Vec cannot fail.
    let _ = write!(out, "{v}");
}

#[cfg(test)]
mod tests {
    use super::push_display;
    use proptest::prelude::*;

    fn text(v: f64) -> String {
        let mut s = Vec::new();
        push_display(&mut s, v);
        String::from_utf8(s).unwrap()
    }

    #[test]
    fn edge_cases_read_as_display_writes_them() {
        let cases = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            100.0,
            0.1,
            0.3,
            1.0 / 3.0,
            1e-7,
            1.5e-5,
            0.001234,
            9.87654321e-3,
            -2.5e-10,
            3e15,
            3e16,
            1e21,
            1e22,
            123456789012345680.0,
            9007199254740993.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            std::f64::consts::PI,
            -9.81,
            0.5e-3,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1973730641628616.2, // an exact tie at 17 digits (…616.25): rounds up, as `Display`
        ];
        for v in cases {
            assert_eq!(text(v), format!("{v}"), "bits {:#x}", v.to_bits());
        }
    }

    #[test]
    fn every_power_of_ten_and_its_neighbours() {
        for e in -324..=308 {
            let p: f64 = format!("1e{e}").parse().unwrap();
            for v in [
                p,
                f64::from_bits(p.to_bits() + 1),
                f64::from_bits(p.to_bits().saturating_sub(1)),
            ] {
                assert_eq!(text(v), format!("{v}"), "bits {:#x}", v.to_bits());
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        /// Any bit pattern: the same characters as `Display`, and the text parses back to
        /// the same bits.
        #[test]
        fn random_bits_read_as_display_writes_them(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            let s = text(v);
            prop_assert_eq!(&s, &format!("{v}"));
            if v.is_finite() {
                prop_assert_eq!(s.parse::<f64>().unwrap().to_bits(), bits);
            }
        }

        /// Values of a flight log's magnitudes (uniform in a few decades around 1).
        #[test]
        fn log_range_values_read_as_display_writes_them(m in -1.0f64..1.0, e in -12i32..6) {
            let v = m * 10f64.powi(e);
            prop_assert_eq!(text(v), format!("{v}"));
        }
    }
}
