//! Time stamps: ISO-8601 parsing to Unix seconds and civil-calendar helpers.
//!
//! All absolute times in the crate are `f64` Unix seconds (UTC). At present-day magnitudes an
//! `f64` resolves 0.24 µs, far below the finest input resolution (0.5 s), so no separate
//! integer/fraction representation is needed.

/// Days from 1970-01-01 to the civil date `y-m-d` (proleptic Gregorian).
pub fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    // Howard Hinnant's algorithm: shift the year to start in March so leap days fall last.
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let m = m as i64;
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Civil date `(y, m, d)` of a day count from 1970-01-01.
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = if z >= 0 { z } else { z - 146_096 } / 146_097;
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

fn days_in_month(y: i64, m: u32) -> u32 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ => {
            if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 {
                29
            } else {
                28
            }
        }
    }
}

/// Unix seconds of a civil date and clock time given in a zone `utc_offset_s` east of UTC.
pub fn unix_from_civil(
    y: i64,
    mo: u32,
    d: u32,
    h: u32,
    mi: u32,
    s: f64,
    utc_offset_s: f64,
) -> Result<f64, String> {
    if !(1..=12).contains(&mo) {
        return Err(format!("month {mo} out of range"));
    }
    if d == 0 || d > days_in_month(y, mo) {
        return Err(format!("day {d} out of range for {y}-{mo:02}"));
    }
    // Hour 24 is tolerated only as 24:00:00 (end of day), as some data loggers write it.
    if h > 24 || (h == 24 && (mi != 0 || s != 0.0)) || mi > 59 || !(0.0..61.0).contains(&s) {
        return Err(format!("clock time {h:02}:{mi:02}:{s} out of range"));
    }
    let days = days_from_civil(y, mo, d);
    Ok(days as f64 * 86_400.0 + h as f64 * 3600.0 + mi as f64 * 60.0 + s - utc_offset_s)
}

/// A parsed time stamp: Unix seconds, and whether the text carried its own UTC offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parsed {
    /// Seconds since 1970-01-01T00:00:00Z.
    pub unix_s: f64,
    /// True when the text had `Z` or `±HH:MM`; false when the default offset was used.
    pub had_offset: bool,
}

/// Parses `YYYY-MM-DD[T ]HH:MM[:SS[.fff]][Z|±HH[:MM]]`.
///
/// A stamp without an offset is read in `default_offset_s`. When `override_offset_s` is given,
/// the clock is read in that zone whatever offset the text states: this is how a file whose
/// stamps are mislabelled (the SRRL file says -06:00 but is MST, -07:00) is read correctly.
pub fn parse_iso8601(
    text: &str,
    default_offset_s: f64,
    override_offset_s: Option<f64>,
) -> Result<Parsed, String> {
    let t = text.trim();
    let b = t.as_bytes();
    let bad = || format!("cannot parse time stamp {t:?} (expected YYYY-MM-DD HH:MM:SS[±HH:MM|Z])");
    if b.len() < 16 {
        return Err(bad());
    }
    let num = |r: std::ops::Range<usize>| -> Result<u32, String> {
        let s = t.get(r).ok_or_else(bad)?;
        if s.bytes().all(|c| c.is_ascii_digit()) {
            s.parse::<u32>().map_err(|_| bad())
        } else {
            Err(bad())
        }
    };
    let y = num(0..4)? as i64;
    if b[4] != b'-' || b[7] != b'-' || !(b[10] == b'T' || b[10] == b' ') || b[13] != b':' {
        return Err(bad());
    }
    let mo = num(5..7)?;
    let d = num(8..10)?;
    let h = num(11..13)?;
    let mi = num(14..16)?;
    let mut i = 16;
    let mut sec = 0.0;
    if i < b.len() && b[i] == b':' {
        let start = i + 1;
        let mut j = start;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        if j == start {
            return Err(bad());
        }
        sec = t[start..j].parse::<f64>().map_err(|_| bad())?;
        i = j;
    }
    let rest = &t[i..];
    let (offset, had_offset) = if rest.is_empty() {
        (default_offset_s, false)
    } else if rest == "Z" || rest == "z" {
        (0.0, true)
    } else {
        let sign = match rest.as_bytes()[0] {
            b'+' => 1.0,
            b'-' => -1.0,
            _ => return Err(bad()),
        };
        let r = &rest[1..];
        let (hh, mm) = match r.len() {
            2 => (r, "00"),
            4 => (&r[0..2], &r[2..4]),
            5 if &r[2..3] == ":" => (&r[0..2], &r[3..5]),
            _ => return Err(bad()),
        };
        let hh: u32 = hh.parse().map_err(|_| bad())?;
        let mm: u32 = mm.parse().map_err(|_| bad())?;
        if hh > 14 || mm > 59 {
            return Err(bad());
        }
        (sign * (hh as f64 * 3600.0 + mm as f64 * 60.0), true)
    };
    let offset = override_offset_s.unwrap_or(offset);
    let unix_s =
        unix_from_civil(y, mo, d, h, mi, sec, offset).map_err(|e| format!("{e} in {t:?}"))?;
    Ok(Parsed { unix_s, had_offset })
}

/// Parses a clock time `HH:MM:SS[.fff]` into seconds after midnight.
pub fn parse_clock(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let parts: Vec<&str> = t.split(':').collect();
    let bad = || format!("cannot parse clock time {t:?} (expected HH:MM:SS)");
    if parts.len() != 3 {
        return Err(bad());
    }
    let h: u32 = parts[0].parse().map_err(|_| bad())?;
    let m: u32 = parts[1].parse().map_err(|_| bad())?;
    let s: f64 = parts[2].parse().map_err(|_| bad())?;
    if h > 24 || m > 59 || !(0.0..60.0).contains(&s) {
        return Err(bad());
    }
    Ok(h as f64 * 3600.0 + m as f64 * 60.0 + s)
}

/// Formats Unix seconds as `YYYY-MM-DDTHH:MM:SS[.fff]Z`.
pub fn format_utc(unix_s: f64) -> String {
    let whole = unix_s.floor();
    let frac = unix_s - whole;
    let secs = whole as i64;
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    let (h, mi, s) = (sod / 3600, (sod % 3600) / 60, sod % 60);
    if frac.abs() < 5e-4 {
        format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{s:02}Z")
    } else {
        let ms = ((frac * 1000.0).round() as i64).min(999);
        format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}:{s:02}.{ms:03}Z")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_round_trip() {
        for z in [-800_000i64, -1, 0, 1, 59, 365, 10_957, 19_723, 2_000_000] {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
    }

    #[test]
    fn parses_the_shipped_formats() {
        let a = parse_iso8601("2018-05-10T12:31:00.500000Z", 0.0, None).unwrap();
        assert_eq!(a.unix_s, 1_525_955_460.5);
        assert!(a.had_offset);
        let b = parse_iso8601("2024-06-24 10:59:08-06:00", 0.0, None).unwrap();
        assert_eq!(b.unix_s, 1_719_248_348.0);
        // The MST override moves every instant one hour later.
        let c = parse_iso8601("2024-06-24 10:59:08-06:00", 0.0, Some(-7.0 * 3600.0)).unwrap();
        assert_eq!(c.unix_s - b.unix_s, 3600.0);
        let d = parse_iso8601("2024-01-01 00:00:00+00:00", 0.0, None).unwrap();
        assert_eq!(d.unix_s, 1_704_067_200.0);
        let e = parse_iso8601("2024-01-01 00:00", -3600.0, None).unwrap();
        assert_eq!(e.unix_s, 1_704_067_200.0 + 3600.0);
        assert!(!e.had_offset);
        assert_eq!(format_utc(a.unix_s), "2018-05-10T12:31:00.500Z");
    }

    #[test]
    fn rejects_garbage() {
        for s in [
            "",
            "2024-13-01 00:00:00",
            "2024-02-30 00:00:00",
            "2024-01-01 25:00:00",
            "2024/01/01 00:00:00",
            "2024-01-01 00:00:00+1",
            "2024-01-01 00:00:00 UTC",
            "yesterday",
        ] {
            assert!(parse_iso8601(s, 0.0, None).is_err(), "{s}");
        }
        assert_eq!(parse_clock("00:00:02").unwrap(), 2.0);
        assert_eq!(parse_clock("23:59:58").unwrap(), 86_398.0);
        assert!(parse_clock("1:2").is_err());
    }
}
