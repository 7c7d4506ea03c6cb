//! Checked conversions of parsed numbers.
//!
//! A number read from a file or the command line reaches an integer only through these
//! functions: `as` from `f64` truncates silently and between integers it wraps (a PSM3 month of
//! 4294967302 once became June that way). The parser modules deny clippy's truncation, sign
//! and wrap cast lints so that no `as` slips back in.

use crate::error::{Error, Result, short};

/// `x` as an `i64`: rounded toward zero, saturating at the ends (NaN is 0). For values already
/// checked to be whole; the callers' own range checks then refuse what saturated.
#[allow(clippy::cast_possible_truncation)]
pub fn saturating_i64(x: f64) -> i64 {
    // `as` from a float saturates (and maps NaN to 0): exactly what is wanted here.
    x as i64
}

/// `x` as a `usize` if it is finite and in `[0, max]`, rounded to the nearest integer; an
/// error naming `field` otherwise.
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn round_usize(field: &str, x: f64, max: usize) -> Result<usize> {
    let r = x.round();
    // usize::MAX as f64 rounds up, so compare in f64 against a bound that is exact.
    let bound = max as f64;
    if !r.is_finite() || r < 0.0 || r > bound {
        return Err(Error::invalid(
            field,
            format!("{} is not a count in [0, {max}]", short(x)),
        ));
    }
    // In [0, max] by the check above.
    Ok(r as usize)
}

/// `ceil(x)` as a `usize` if it is finite and in `[0, max]`.
pub fn ceil_usize(field: &str, x: f64, max: usize) -> Result<usize> {
    round_usize(field, x.ceil(), max)
}

/// `floor(x)` as a `usize` clamped to `[0, max]` (NaN gives 0): for indices computed from
/// checked inputs, where clamping is the intended meaning.
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn floor_index(x: f64, max: usize) -> usize {
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    let bound = max as f64;
    if x >= bound {
        return max;
    }
    // In [0, max) by the checks above.
    x.floor() as usize
}

/// A `u64` as a `usize`, or an error naming `field` (on 32-bit targets large values do not fit).
pub fn usize_of(field: &str, x: u64) -> Result<usize> {
    usize::try_from(x).map_err(|_| Error::invalid(field, format!("{x} is too large")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_refuse_what_does_not_fit() {
        assert_eq!(round_usize("x", 2.4, 10).unwrap(), 2);
        assert!(round_usize("x", -1.0, 10).is_err());
        assert!(round_usize("x", 11.0, 10).is_err());
        assert!(round_usize("x", f64::NAN, 10).is_err());
        assert!(round_usize("x", 1e300, usize::MAX).is_err());
        assert_eq!(ceil_usize("x", 2.1, 10).unwrap(), 3);
        assert_eq!(floor_index(-3.0, 5), 0);
        assert_eq!(floor_index(f64::NAN, 5), 0);
        assert_eq!(floor_index(7.5, 5), 5);
        assert_eq!(floor_index(2.9, 5), 2);
        assert_eq!(saturating_i64(1e300), i64::MAX);
    }
}
