//! Fast CSV cells: `f64` written exactly as its `Display` writes it (the shortest digits that
//! read back to the same value, never an exponent), from Żmij's shortest digits (the same digits
//! `Display`'s Grisu/Dragon search finds; a test compares the two on millions of values).
//! Writing a day-long trace spent three quarters of its time in `core::fmt`, then half of what
//! was left in Ryū, which Żmij (Schubfach with a faster digit output) does in under half the time.

/// Appends `v` to `out` as `format!("{v}")` would.
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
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
    let (a, fraction) = (v.abs(), fraction_bits(v));
    if ties(a, fraction) {
        // An exact tie between two shortest candidates: Żmij rounds it to even, `Display` up.
        return display(out, v);
    }
    if fraction <= 0 {
        // A whole number below 2^53 (larger ones may tie): its digits, exactly (`Display`
        // writes -0.0 as "-0").
        if v.is_sign_negative() {
            out.push(b'-');
        }
        // Exact: a whole number of magnitude below 2^53.
        push_u64(out, a as u64);
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    if (1.1e-5..9.9e15).contains(&a) {
        // Żmij writes the first digit's decimal exponent -5 to 15 without an exponent (its
        // `FIXED_DEC_EXP`, not a documented promise: Cargo.lock pins the version, and the tests
        // below compare the final text with `Display` on millions of values), and the shortest
        // digits of these round to no other exponent; not whole, so no ".0" either.
        // (Reading the text back to look cost a fifth of the writing time.)
        out.extend_from_slice(s);
        return;
    }
    // An exponent is the text's last 2 to 5 bytes ("e-7" to "e+308").
    let tail = s.len().saturating_sub(5);
    let Some(e) = s[tail..].iter().position(|&c| c == b'e').map(|i| tail + i) else {
        // Żmij writes whole numbers with ".0"; `Display` does not.
        out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
        return;
    };
    // "d.ddde-x" or "d.ddde+x" (or without the point): the digits and the decimal exponent of
    // the first one.
    let (mant, exp) = (&s[..e], &s[e + 1..]);
    let (neg, mant) = match mant.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, mant),
    };
    let digits: Vec<u8> = mant.iter().copied().filter(|&c| c != b'.').collect();
    let (eneg, eabs) = match exp.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, exp),
    };
    let x = eabs
        .iter()
        .fold(0usize, |a, &c| a * 10 + usize::from(c - b'0'));
    if neg {
        out.push(b'-');
    }
    if eneg {
        // 1.234e-7 -> 0.0000001234
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', x - 1));
        out.extend_from_slice(&digits);
    } else if x + 1 >= digits.len() {
        // 1.234e30 -> 1234 followed by 27 zeros
        out.extend_from_slice(&digits);
        out.extend(std::iter::repeat_n(b'0', x + 1 - digits.len()));
    } else {
        out.extend_from_slice(&digits[..=x]);
        out.push(b'.');
        out.extend_from_slice(&digits[x + 1..]);
    }
}

/// Whether Żmij's digits of a finite `v` (of magnitude `abs`, with a binary fraction of
/// `fraction_bits` bits: [`fraction_bits`]) may differ from `Display`'s. Both write the shortest digits that
/// read back to `v`; when two candidates of that length are equally close to `v` (it lies
/// exactly halfway between them) Żmij takes the even one, `Display` the one away from zero.
/// Halfway means the exact decimal expansion of `v` ends one digit after the shortest one, in a
/// 5, with at most 18 significant digits: so `v = m 2^-k` with a short binary fraction
/// (`1 <= k <= 25`: for `|v| >= 1` the expansion has at least `k + 1` digits, for `|v| < 1`
/// it is `m 5^k`, and `5^26 > 1e18`), or an integer of `2^53` or more (spacing 2 and up).
/// Integers below `2^53` are exact and have no nearer shorter neighbour. Those few values are
/// written by `Display` itself.
///
/// The fraction's length is read off the bits (the float test `v.fract() != 0 && (v *
/// 2^25).fract() == 0` cost two calls into libm per cell).
fn ties(abs: f64, fraction_bits: i64) -> bool {
    abs >= TWO_53 || (1..=25).contains(&fraction_bits)
}

/// [`ties`] of `v`.
#[cfg(test)]
fn might_tie(v: f64) -> bool {
    ties(v.abs(), fraction_bits(v))
}

/// 2^53: from here on every float is a whole number.
const TWO_53: f64 = 9_007_199_254_740_992.0;

/// Writes `v` with `Display` itself.
fn display(out: &mut Vec<u8>, v: f64) {
    use std::io::Write;
    let _ = write!(out, "{v}");
}

/// The number of bits of the binary fraction of finite `v` (0 or less: a whole number): with
/// `v = m 2^e`, `m` the significand, it is `-(e + trailing_zeros(m))`.
fn fraction_bits(v: f64) -> i64 {
    let bits = v.to_bits();
    let biased = i64::try_from((bits >> 52) & 0x7ff).unwrap_or(0);
    let frac = bits & ((1 << 52) - 1);
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), biased - 1075)
    };
    if m == 0 {
        return 0;
    }
    -(e + i64::from(m.trailing_zeros()))
}

/// Appends `v` in decimal.
pub fn push_u64(out: &mut Vec<u8>, v: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    let mut x = v;
    loop {
        i -= 1;
        // A digit: x % 10 < 10.
        buf[i] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(v: f64) {
        let mut out = Vec::new();
        push_f64(&mut out, v);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            format!("{v}"),
            "{v:e} ({:#x})",
            v.to_bits()
        );
    }

    #[test]
    fn floats_are_written_as_display_writes_them() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.03,
            1e16,
            1e17,
            1.5e300,
            1e-5,
            1e-6,
            1.234e-7,
            123.456,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            86_399.0,
            2.5e15,
            9.007_199_254_740_993e15,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.000_012_3,
            12_345_678_901_234_567.0,
            // The whole-number path and the edges of the no-exponent range.
            -12.0,
            86_400.0,
            9_007_199_254_740_991.0,
            -9_007_199_254_740_991.0,
            9.9e15,
            f64::from_bits(9.9e15_f64.to_bits() - 1),
            9_999_999_999_999_998.0,
            1.1e-5,
            f64::from_bits(1.1e-5_f64.to_bits() - 1),
            1e-5,
            9.999_999_999_999_999e-6,
            -1.1e-5,
        ] {
            same(v);
        }
        // Halfway cases: quarters and eighths near 2^50..2^53, short binary fractions.
        for k in 0..200_000u64 {
            same(1.5e15 + k as f64 * 0.25 + 0.125);
            same((k as f64 + 0.5) / 33_554_432.0);
            same(9.0e15 + k as f64 * 2.0);
        }
        // Random bit patterns (every exponent) and random values of trace magnitudes.
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..2_000_000 {
            let s = xorshift(&mut s);
            same(f64::from_bits(s));
            same((s >> 11) as f64 / (1u64 << 53) as f64 * 1e5);
            // Whole numbers of every size below 2^53, both signs.
            let w = (s >> (11 + s % 53)) as f64;
            same(w);
            same(-w);
        }
    }

    /// The next value of a xorshift64 stream.
    fn xorshift(s: &mut u64) -> u64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        *s
    }

    /// The float form of [`might_tie`]'s test, as it was first written.
    fn might_tie_by_floats(v: f64) -> bool {
        v.abs() >= 9_007_199_254_740_992.0
            || (v.fract() != 0.0 && (v * 33_554_432.0).fract() == 0.0)
    }

    #[test]
    fn the_tie_test_on_bits_agrees_with_the_float_form() {
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let check = |v: f64| {
            if v.is_finite() {
                assert_eq!(
                    might_tie(v),
                    might_tie_by_floats(v),
                    "{v:e} ({:#x})",
                    v.to_bits()
                );
            }
        };
        for k in 0..64 {
            // Around each fraction length and the 2^53 edge, both signs, subnormals.
            let p = 2f64.powi(k - 30);
            for v in [
                p,
                1.0 + p,
                3.0 * p,
                2f64.powi(53) - p,
                f64::MIN_POSITIVE * p,
                5e-324,
            ] {
                check(v);
                check(-v);
            }
        }
        for _ in 0..2_000_000 {
            let s = xorshift(&mut s);
            check(f64::from_bits(s));
            check((s >> 11) as f64 / (1u64 << 53) as f64 * 1e5);
            check(((s >> 20) as f64) / 2f64.powi((s % 40) as i32));
        }
    }

    #[test]
    fn integers_are_written_in_decimal() {
        for v in [0, 1, 9, 10, 99, 100, 12_345, u64::MAX] {
            let mut out = Vec::new();
            push_u64(&mut out, v);
            assert_eq!(String::from_utf8(out).unwrap(), v.to_string());
        }
    }
}
