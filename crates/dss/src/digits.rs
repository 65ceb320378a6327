//! Numbers written with a fixed number of significant digits: the CSV option
//! `[output] csv_digits = N` (`--csv-digits N`) of [`crate::table::CsvWriter`].
//!
//! [`write()`] writes `v` rounded to `N` significant digits (1 ≤ N ≤ [`MAX`]), exactly as
//! `format!("{:.*e}", N - 1, v)` rounds it (the decimal nearest to the exact binary value; a tie,
//! where the exact value lies halfway, as the standard library breaks it), with trailing zeros
//! dropped, in the layout of the default shortest round-trip format ([`crate::table::format_f64`]):
//! positional for decimal exponents −5 to 15 (`0.001234568`, `1234.5`, `1230000.0`), scientific
//! otherwise (`1.234568e-7`, `6.02e23`); `-0` is `0`, NaN `NaN`, infinities `inf` and `-inf`.
//! pandas and Rust's `str::parse::<f64>` read every form without options.
//!
//! # Method
//! For `N` ≤ 15 and a decimal exponent whose power of ten is exact in an `f64` (10⁰ … 10²²), the
//! value is scaled to `N` digits before the point with one correctly rounded multiplication or
//! division (`|v|·10^k`, an error of at most half an ulp of a number below 10¹⁵ < 2⁵⁰, i.e. at most
//! 1/16) and rounded to the nearest integer. Where the scaled value lies within one ulp of a
//! half-integer, the rounding cannot be decided from it and the standard library's exact
//! formatter decides (`{:.*e}`, Grisu with its exact fallback); it also formats every value
//! outside the fast path (`N` of 16 or 17, exponents beyond ±22 − N, subnormals). The test
//! `digits::tests` checks every class of `f64` against `{:.*e}`.

use std::io::Write as _;

/// The most significant digits (17 digits identify every `f64`).
pub const MAX: u8 = 17;

/// Exact powers of ten in an `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The exponent of [`POW10_NEAR`]'s first power.
const POW10_NEAR_MIN: i32 = -30;

/// The f64 nearest to 10^k for k = −30 … 40 (the decimal exponents of the fast path, and one
/// more).
#[rustfmt::skip]
const POW10_NEAR: [f64; 71] = [1e-30, 1e-29, 1e-28, 1e-27, 1e-26, 1e-25, 1e-24, 1e-23, 1e-22, 1e-21, 1e-20, 1e-19, 1e-18, 1e-17, 1e-16, 1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22, 1e23, 1e24, 1e25, 1e26, 1e27, 1e28, 1e29, 1e30, 1e31, 1e32, 1e33, 1e34, 1e35, 1e36, 1e37, 1e38, 1e39, 1e40];

/// The fast path's largest `N`.
const FAST_MAX: u8 = 15;

/// `|v|` (finite, non-zero) as `(digits, exponent)`: the integer of exactly `n` digits
/// (10^(n−1) ≤ digits < 10^n) and the decimal exponent `e` with `|v| ≈ digits·10^(e − n + 1)`,
/// rounded to nearest; `None` where the fast path cannot decide.
#[inline]
fn fast(a: f64, n: u8) -> Option<(u64, i32)> {
    if n > FAST_MAX || a < f64::MIN_POSITIVE {
        return None;
    }
    let n = i32::from(n);
    // floor(log10(a)) from the binary exponent: floor(bin·log10 2) as (bin·78913) >> 18 (exact
    // for |bin| < 1650; the shift floors negative products too) is low by at most one, which one
    // comparison with the next power of ten settles (a literal: the f64 nearest to it; where `a`
    // lies within its rounding, the range checks below send the value to the exact formatter).
    let bin = ((a.to_bits() >> 52) as i32) - 1023;
    let low = (bin * 78913) >> 18;
    let next = usize::try_from(low + 1 - POW10_NEAR_MIN).ok()?;
    let e = low + i32::from(a >= *POW10_NEAR.get(next)?);
    let k = n - 1 - e;
    let scaled = match k {
        0..=22 => a * POW10[k as usize],
        -22..=-1 => a / POW10[(-k) as usize],
        _ => return None,
    };
    if !(POW10[(n - 1) as usize]..POW10[n as usize]).contains(&scaled) {
        return None;
    }
    // 0 < scaled < 10^15: the cast truncates, i.e. floors (without a call to libm's `floor`,
    // which `roundsd` would need SSE4.1 for), and the difference is exact.
    let floor = scaled as u64;
    let frac = scaled - floor as f64;
    // One ulp of `scaled` (< 2^50): the scaling's error is at most half of it.
    let ulp = f64::from_bits(scaled.to_bits() + 1) - scaled;
    if (frac - 0.5).abs() <= ulp {
        return None;
    }
    let digits = floor + u64::from(frac > 0.5);
    if digits == POW10[n as usize] as u64 {
        // 9.99…5 rounded up: 10^n is 1 followed by n zeros, one decade up.
        return Some((digits / 10, e + 1));
    }
    Some((digits, e))
}

/// `|v|` (finite, non-zero) as [`fast`]'s `(digits, exponent)`, by the standard library's exact
/// formatter.
fn exact(a: f64, n: u8) -> (u64, i32) {
    let mut buf = [0u8; 48];
    let mut cur = std::io::Cursor::new(&mut buf[..]);
    // 17 digits, a point, `e`, a sign and 3 exponent digits fit in 48 bytes.
    let _ = write!(cur, "{:.*e}", usize::from(n) - 1, a);
    let len = cur.position() as usize;
    let text = &buf[..len];
    let (mut digits, mut exp, mut neg, mut in_exp) = (0u64, 0i32, false, false);
    for &c in text {
        match c {
            b'0'..=b'9' if in_exp => exp = 10 * exp + i32::from(c - b'0'),
            b'0'..=b'9' => digits = 10 * digits + u64::from(c - b'0'),
            b'e' => in_exp = true,
            b'-' => neg = true,
            _ => {}
        }
    }
    (digits, if neg { -exp } else { exp })
}

/// Room for any text of [`format()`]: a sign, `0.`, four zeros and 17 digits, or 17 digits, a
/// point, `e`, a sign and three exponent digits.
pub const TEXT_MAX: usize = 32;

/// A few bytes written into a fixed buffer.
struct Text<'a> {
    buf: &'a mut [u8; TEXT_MAX],
    len: usize,
}

impl Text<'_> {
    #[inline(always)]
    fn push(&mut self, c: u8) {
        self.buf[self.len] = c;
        self.len += 1;
    }

    #[inline(always)]
    fn extend(&mut self, s: &[u8]) {
        self.buf[self.len..self.len + s.len()].copy_from_slice(s);
        self.len += s.len();
    }

    #[inline(always)]
    fn zeros(&mut self, n: usize) {
        self.buf[self.len..self.len + n].fill(b'0');
        self.len += n;
    }
}

/// `v` rounded to `n` significant digits (1 ≤ n ≤ [`MAX`]; outside, clamped), in the format of
/// the module documentation, formatted into `buf`.
pub fn format(v: f64, n: u8, buf: &mut [u8; TEXT_MAX]) -> &[u8] {
    let special: &[u8] = if v == 0.0 {
        b"0"
    } else if v.is_nan() {
        b"NaN"
    } else if v == f64::INFINITY {
        b"inf"
    } else if v == f64::NEG_INFINITY {
        b"-inf"
    } else {
        b""
    };
    if !special.is_empty() {
        buf[..special.len()].copy_from_slice(special);
        return &buf[..special.len()];
    }
    let n = n.clamp(1, MAX);
    let a = v.abs();
    let (digits, e) = fast(a, n).unwrap_or_else(|| exact(a, n));
    // Exactly n digits (10^(n−1) ≤ digits < 10^n), trailing zeros dropped.
    let mut itoa = itoa::Buffer::new();
    let all = itoa.format(digits).as_bytes();
    let len = all.iter().rposition(|&c| c != b'0').map_or(1, |i| i + 1);
    let text = &all[..len];
    let mut out = Text {
        buf: &mut *buf,
        len: 0,
    };
    if v < 0.0 {
        out.push(b'-');
    }
    let len = len as i32;
    if (-5..=15).contains(&e) {
        if len - 1 <= e {
            // 123e5 -> 12300000.0
            out.extend(text);
            out.zeros((e + 1 - len) as usize);
            out.extend(b".0");
        } else if e >= 0 {
            // 1234e1 -> 12.34
            let (int, frac) = text.split_at(e as usize + 1);
            out.extend(int);
            out.push(b'.');
            out.extend(frac);
        } else {
            // 1234e-3 -> 0.001234
            out.extend(b"0.");
            out.zeros((-e - 1) as usize);
            out.extend(text);
        }
    } else {
        out.push(text[0]);
        if len > 1 {
            out.push(b'.');
            out.extend(&text[1..]);
        }
        out.push(b'e');
        if e < 0 {
            out.push(b'-');
        }
        let mut b = itoa::Buffer::new();
        out.extend(b.format(e.unsigned_abs()).as_bytes());
    }
    let len = out.len;
    &buf[..len]
}

/// [`format()`], appended to `out`.
pub fn write(v: f64, n: u8, out: &mut Vec<u8>) {
    let mut buf = [0u8; TEXT_MAX];
    out.extend_from_slice(format(v, n, &mut buf));
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn text(v: f64, n: u8) -> String {
        let mut out = Vec::new();
        write(v, n, &mut out);
        String::from_utf8(out).unwrap()
    }

    /// The value `format!("{:.*e}")` gives, and the check that `text` is a decimal of at most
    /// `n` significant digits equal to it.
    fn check(v: f64, n: u8) {
        let got = text(v, n);
        if v.is_nan() {
            assert_eq!(got, "NaN");
            return;
        }
        if v == 0.0 {
            assert_eq!(got, "0", "{v:e}");
            return;
        }
        if v.is_infinite() {
            assert_eq!(got, if v > 0.0 { "inf" } else { "-inf" });
            return;
        }
        let want = format!("{:.*e}", usize::from(n) - 1, v);
        // Two decimals of at most 17 significant digits that read back to the same f64 are the
        // same decimal when both have n ≤ 15 digits; for 16 and 17 both come from `{:.*e}`.
        let (g, w): (f64, f64) = (got.parse().unwrap(), want.parse().unwrap());
        assert_eq!(
            g.to_bits(),
            w.to_bits(),
            "{v:e} to {n} digits: {got} vs {want}"
        );
        let sig = got
            .trim_start_matches('-')
            .split('e')
            .next()
            .unwrap()
            .replace('.', "");
        let sig = sig.trim_start_matches('0').trim_end_matches('0');
        assert!(sig.len() <= usize::from(n), "{got}: more than {n} digits");
        assert!(!got.starts_with("-0") || got.starts_with("-0."), "{got}");
        // The fast path, where it decides, agrees with the exact formatter's digits.
        if let Some(f) = fast(v.abs(), n) {
            assert_eq!(f, exact(v.abs(), n), "{v:e} to {n} digits");
        }
    }

    #[test]
    fn known_texts() {
        assert_eq!(text(0.0012345678, 7), "0.001234568");
        assert_eq!(text(-0.0012345678, 7), "-0.001234568");
        assert_eq!(text(1.0, 7), "1.0");
        assert_eq!(text(-0.0, 7), "0");
        assert_eq!(text(1234567.0, 3), "1230000.0");
        assert_eq!(text(12.34, 9), "12.34");
        assert_eq!(text(9.9999996, 7), "10.0");
        assert_eq!(text(1.25e-7, 7), "1.25e-7");
        assert_eq!(text(6.02214076e23, 3), "6.02e23");
        assert_eq!(text(f64::MIN_POSITIVE / 3.0, 4), "7.417e-309");
        assert_eq!(text(f64::MAX, 9), "1.79769313e308");
        assert_eq!(text(f64::NEG_INFINITY, 9), "-inf");
        assert_eq!(text(f64::NAN, 9), "NaN");
        // Ties of the exact binary value, broken as the standard library breaks them.
        for (v, n) in [(0.125, 2), (2.5, 1), (0.375, 2), (1e23, 1)] {
            check(v, n);
        }
    }

    #[test]
    fn every_digit_count_on_hard_values() {
        let hard = [
            1.0,
            0.1,
            0.3,
            2.0 / 3.0,
            9.5,
            9.95,
            0.95,
            99.95,
            1e15 - 0.5,
            4.35,
            1.0000005,
            123456789012345.5,
            1e-5,
            9.999999999999999e-6,
            1e16,
            1e22,
            1e-22,
            5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::EPSILON,
        ];
        for n in 1..=MAX {
            for &v in &hard {
                check(v, n);
                check(-v, n);
                check(f64::from_bits(v.to_bits() + 1), n);
                check(f64::from_bits(v.to_bits() - 1), n);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        /// Any bit pattern: every class of f64 (zeros, subnormals, normals, infinities, NaNs).
        #[test]
        fn any_bits_round_as_the_standard_library(bits in any::<u64>(), n in 1u8..=MAX) {
            check(f64::from_bits(bits), n);
        }

        /// The values a test records: magnitudes of 1e-12 to 1e7 with every digit count.
        #[test]
        fn record_like_values_round_as_the_standard_library(
            m in 1.0f64..10.0, e in -12i32..8, neg in any::<bool>(), n in 1u8..=MAX,
        ) {
            let v = m * 10f64.powi(e);
            check(if neg { -v } else { v }, n);
        }

        /// Values with few digits, where a digit count lands on or beside a tie.
        #[test]
        fn short_decimals_round_as_the_standard_library(
            k in 1u64..100_000_000, e in -15i32..15, n in 1u8..=9,
        ) {
            let v: f64 = format!("{k}e{e}").parse().unwrap();
            check(v, n);
            check(f64::from_bits(v.to_bits() + 1), n);
            check(f64::from_bits(v.to_bits() - 1), n);
        }
    }
}
