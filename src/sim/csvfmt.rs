//! Fast CSV cells: `f64` written exactly as its `Display` writes it (the shortest digits that
//! read back to the same value, never an exponent), from Ryū's shortest digits (the same digits
//! `Display`'s Grisu/Dragon search finds; a test compares the two on millions of values).
//! Writing a day-long trace spent three quarters of its time in `core::fmt`.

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
    let mut buf = ryu::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    if might_tie(v) {
        // An exact tie between two 17-digit candidates: Ryū rounds it to even, `Display` up.
        use std::io::Write;
        let _ = write!(out, "{v}");
        return;
    }
    let Some(e) = s.iter().position(|&c| c == b'e') else {
        // Ryū writes whole numbers with ".0"; `Display` does not.
        out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
        return;
    };
    // "d.ddde±x" (or "de±x"): the digits and the decimal exponent of the first one.
    let (mant, exp) = (&s[..e], &s[e + 1..]);
    let (neg, mant) = match mant.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, mant),
    };
    let digits: Vec<u8> = mant.iter().copied().filter(|&c| c != b'.').collect();
    let (eneg, eabs) = match exp.split_first() {
        Some((b'-', rest)) => (true, rest),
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

/// Whether Ryū's digits of `v` may differ from `Display`'s. Both write the shortest digits that
/// read back to `v`; when two candidates of that length are equally close to `v` (it lies
/// exactly halfway between them) Ryū takes the even one, `Display` the one away from zero.
/// Halfway means the exact decimal expansion of `v` ends one digit after the shortest one, in a
/// 5, with at most 18 significant digits: so `v = m 2^-k` with a short binary fraction
/// (`1 <= k <= 25`: for `|v| >= 1` the expansion has at least `k + 1` digits, for `|v| < 1`
/// it is `m 5^k`, and `5^26 > 1e18`), or an integer of `2^53` or more (spacing 2 and up).
/// Integers below `2^53` are exact and have no nearer shorter neighbour. Those few values are
/// written by `Display` itself.
fn might_tie(v: f64) -> bool {
    const TWO_53: f64 = 9_007_199_254_740_992.0;
    v.abs() >= TWO_53 || (v.fract() != 0.0 && (v * 33_554_432.0).fract() == 0.0)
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
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            same(f64::from_bits(s));
            same((s >> 11) as f64 / (1u64 << 53) as f64 * 1e5);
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
