//! Time stamps: ISO-8601 parsing to Unix seconds and the calendar facts the models need, on
//! top of `jiff` (no hand-written byte slicing or calendar arithmetic: a multi-byte character in
//! a stamp is a parse error like any other, never a panic).
//!
//! All absolute times in the crate are `f64` Unix seconds (UTC). At present-day magnitudes an
//! `f64` resolves 0.24 µs, far below the finest input resolution (0.5 s), so no separate
//! integer/fraction representation is needed.

use jiff::civil::{Date, DateTime, Time};
use jiff::fmt::temporal::{Pieces, PiecesOffset};
use jiff::tz::Offset;
use jiff::{SignedDuration, Timestamp};

/// Earliest year a time stamp may carry (well before any instrument record).
pub const MIN_YEAR: i16 = 1800;
/// Latest year a time stamp may carry.
pub const MAX_YEAR: i16 = 2200;
/// The first instant of [`MIN_YEAR`], Unix s (1800-01-01T00:00:00Z).
pub const MIN_UNIX_S: f64 = -5_364_662_400.0;
/// The end of [`MAX_YEAR`], Unix s (2201-01-01T00:00:00Z).
pub const MAX_UNIX_S: f64 = 7_289_654_400.0;
/// Largest UTC offset accepted, h (the real zones span -12 to +14).
pub const MAX_OFFSET_H: f64 = 14.0;

/// A parsed time stamp: Unix seconds, and whether the text carried its own UTC offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parsed {
    /// Seconds since 1970-01-01T00:00:00Z.
    pub unix_s: f64,
    /// True when the text had `Z` or `±HH:MM`; false when the default offset was used.
    pub had_offset: bool,
}

/// A fixed offset of `s` seconds east of UTC, if it is a whole second within ±14 h.
fn offset_from_s(s: f64) -> Result<Offset, String> {
    if !(s.is_finite() && s.abs() <= MAX_OFFSET_H * 3600.0 && s.fract() == 0.0) {
        return Err(format!(
            "UTC offset of {s} s is not a whole second within ±{MAX_OFFSET_H} h"
        ));
    }
    // In range by the check above, so the conversion is exact.
    let whole = i32::try_from(crate::num::saturating_i64(s)).map_err(|e| e.to_string())?;
    Offset::from_seconds(whole).map_err(|e| e.to_string())
}

/// Unix seconds of a timestamp, with its fraction.
fn unix_of(ts: Timestamp) -> f64 {
    ts.as_second() as f64 + f64::from(ts.subsec_nanosecond()) * 1e-9
}

/// Unix seconds of the civil time `dt` read in the zone `utc_offset_s` east of UTC.
fn unix_of_civil(dt: DateTime, utc_offset_s: f64) -> Result<f64, String> {
    if !(MIN_YEAR..=MAX_YEAR).contains(&dt.year()) {
        return Err(format!(
            "year {} outside {MIN_YEAR}..={MAX_YEAR}",
            dt.year()
        ));
    }
    let off = offset_from_s(utc_offset_s)?;
    off.to_timestamp(dt).map(unix_of).map_err(|e| e.to_string())
}

/// Unix seconds of a civil date and clock time given in a zone `utc_offset_s` east of UTC,
/// each part range-checked (month 1–12, the month's days, hour 0–23, minute 0–59, second in
/// [0, 60)). Parts arrive as parsed integers; none is narrowed without a check.
pub fn unix_from_civil(
    y: i64,
    mo: i64,
    d: i64,
    h: i64,
    mi: i64,
    s: f64,
    utc_offset_s: f64,
) -> Result<f64, String> {
    let narrow = |what: &str, v: i64| -> Result<i8, String> {
        i8::try_from(v).map_err(|_| format!("{what} {v} out of range"))
    };
    let year = i16::try_from(y).map_err(|_| format!("year {y} out of range"))?;
    let date = Date::new(year, narrow("month", mo)?, narrow("day", d)?)
        .map_err(|e| format!("no such date {y}-{mo:02}-{d:02}: {e}"))?;
    if !(0.0..60.0).contains(&s) {
        return Err(format!("second {s} out of range"));
    }
    let whole = s.floor();
    // In [0, 60) by the check above, the fraction in [0, 1e9).
    let sec = i8::try_from(crate::num::saturating_i64(whole)).map_err(|e| e.to_string())?;
    let nanos = i32::try_from(crate::num::saturating_i64(
        ((s - whole) * 1e9).round().min(999_999_999.0),
    ))
    .map_err(|e| e.to_string())?;
    let time = Time::new(narrow("hour", h)?, narrow("minute", mi)?, sec, nanos)
        .map_err(|e| format!("no such clock time {h:02}:{mi:02}:{s}: {e}"))?;
    unix_of_civil(date.to_datetime(time), utc_offset_s)
}

/// Parses an ISO-8601 / RFC 3339 date and time with an optional offset:
/// `YYYY-MM-DD[T ]HH:MM[:SS[.fff]][Z|±HH[:MM]]` (and ISO's basic forms).
///
/// A stamp without an offset is read in `default_offset_s`. When `override_offset_s` is given,
/// the clock is read in that zone whatever offset the text states: this is how a file whose
/// stamps are mislabelled (the SRRL file says -06:00 but is MST, -07:00) is read correctly.
/// Named zones (`[America/Denver]`) are refused: the workbench carries no zone database, and a
/// fixed offset says exactly what the stamp means.
pub fn parse_iso8601(
    text: &str,
    default_offset_s: f64,
    override_offset_s: Option<f64>,
) -> Result<Parsed, String> {
    let t = text.trim();
    let bad = |why: &str| {
        format!("cannot parse time stamp {t:?} (expected YYYY-MM-DD HH:MM:SS[±HH:MM|Z]): {why}")
    };
    if t.len() > 64 {
        return Err(bad("longer than 64 bytes"));
    }
    let pieces = Pieces::parse(t).map_err(|e| bad(&e.to_string()))?;
    if pieces.time_zone_annotation().is_some() {
        return Err(bad(
            "named time zones are not supported; give a numeric offset",
        ));
    }
    let time = pieces.time().ok_or_else(|| bad("no clock time"))?;
    let (offset_s, had_offset) = match pieces.offset() {
        None => (default_offset_s, false),
        Some(PiecesOffset::Zulu) => (0.0, true),
        Some(o) => (f64::from(o.to_numeric_offset().seconds()), true),
    };
    if offset_s.abs() > MAX_OFFSET_H * 3600.0 {
        return Err(bad("offset beyond ±14 h"));
    }
    let offset_s = override_offset_s.unwrap_or(offset_s);
    let unix_s = unix_of_civil(pieces.date().to_datetime(time), offset_s).map_err(|e| bad(&e))?;
    Ok(Parsed { unix_s, had_offset })
}

/// Parses a clock time `HH:MM:SS[.fff]` into seconds after midnight.
pub fn parse_clock(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let bad = |why: String| format!("cannot parse clock time {t:?} (expected HH:MM:SS): {why}");
    if t.len() > 32 {
        return Err(bad("longer than 32 bytes".into()));
    }
    // strptime, not `Time::from_str`: the latter takes a whole datetime and drops an offset.
    let time = jiff::fmt::strtime::parse("%H:%M:%S%.f", t)
        .and_then(|b| b.to_time())
        .map_err(|e| bad(e.to_string()))?;
    let since = time.duration_since(Time::midnight());
    Ok(since.as_secs_f64())
}

/// The timestamp of Unix seconds `unix_s`, when it is finite and within jiff's range.
fn timestamp(unix_s: f64) -> Option<Timestamp> {
    let d = SignedDuration::try_from_secs_f64(unix_s).ok()?;
    Timestamp::from_duration(d).ok()
}

/// Formats Unix seconds as `YYYY-MM-DDTHH:MM:SS[.fff]Z` (to the millisecond).
pub fn format_utc(unix_s: f64) -> String {
    let Some(ts) = timestamp(unix_s) else {
        return format!("<{unix_s} s: not a representable instant>");
    };
    let ts = ts
        .round(jiff::Unit::Millisecond)
        .unwrap_or(ts)
        .to_zoned(jiff::tz::TimeZone::UTC);
    if ts.subsec_nanosecond() == 0 {
        ts.strftime("%Y-%m-%dT%H:%M:%SZ").to_string()
    } else {
        ts.strftime("%Y-%m-%dT%H:%M:%S%.3fZ").to_string()
    }
}

/// Day of the year (1 = 1 January, UTC) of Unix seconds `unix_s`; 1 for an instant outside
/// the calendar's range (the callers' inputs are range-checked long before).
pub fn day_of_year(unix_s: f64) -> f64 {
    match timestamp(unix_s) {
        Some(ts) => f64::from(ts.to_zoned(jiff::tz::TimeZone::UTC).day_of_year()),
        None => 1.0,
    }
}

/// Most days a day set may name (a century: each is a run).
pub const MAX_DAYS: usize = 36_600;

/// A calendar day, as `YYYY-MM-DD`.
fn parse_date(text: &str) -> Result<Date, String> {
    let t = text.trim();
    let bad = |why: String| format!("cannot read {t:?} as a day YYYY-MM-DD: {why}");
    if t.len() != 10 {
        return Err(bad("not 10 characters".into()));
    }
    let d: Date = t.parse().map_err(|e: jiff::Error| bad(e.to_string()))?;
    if d.year() < MIN_YEAR || d.year() > MAX_YEAR {
        return Err(bad(format!("year outside {MIN_YEAR}..{MAX_YEAR}")));
    }
    Ok(d)
}

/// Expands a day set: each item is a day (`2017-06-21`), an inclusive range
/// (`2017-06-01..2017-06-30`) or a whole year (`2017`). Days are returned in the order given;
/// a day named twice, a reversed range, or more than [`MAX_DAYS`] days in all is an error
/// (`Err((item index, message))`), counted before anything is listed.
pub fn expand_days(items: &[String]) -> Result<Vec<Date>, (usize, String)> {
    let mut spans: Vec<(Date, Date)> = Vec::with_capacity(items.len().min(MAX_DAYS));
    let mut total: i64 = 0;
    for (i, item) in items.iter().enumerate() {
        let t = item.trim();
        let (a, b) = if let Some((x, y)) = t.split_once("..") {
            (parse_date(x), parse_date(y))
        } else if t.len() == 4 && t.bytes().all(|c| c.is_ascii_digit()) {
            let y: i16 = t.parse().map_err(|_| (i, format!("{t:?} is not a year")))?;
            if !(MIN_YEAR..=MAX_YEAR).contains(&y) {
                return Err((i, format!("year {y} outside {MIN_YEAR}..{MAX_YEAR}")));
            }
            (
                Date::new(y, 1, 1).map_err(|e| e.to_string()),
                Date::new(y, 12, 31).map_err(|e| e.to_string()),
            )
        } else {
            (parse_date(t), parse_date(t))
        };
        let (a, b) = (a.map_err(|e| (i, e))?, b.map_err(|e| (i, e))?);
        if b < a {
            return Err((i, format!("the range {t:?} ends before it starts")));
        }
        let n = i64::from((b - a).get_days()) + 1;
        total = total.saturating_add(n);
        if total > i64::try_from(MAX_DAYS).unwrap_or(i64::MAX) {
            return Err((i, format!("more than {MAX_DAYS} days in all")));
        }
        spans.push((a, b));
    }
    let mut days: Vec<Date> = Vec::new();
    // The item that names a day already named is the one at fault (the later one).
    let mut seen = std::collections::HashSet::new();
    for (i, (a, b)) in spans.into_iter().enumerate() {
        let mut d = a;
        loop {
            if !seen.insert(d) {
                return Err((i, format!("the day {d} is named more than once")));
            }
            days.push(d);
            if d >= b {
                break;
            }
            d = d.tomorrow().map_err(|e| (items.len(), e.to_string()))?;
        }
    }
    Ok(days)
}

/// Unix seconds of `day` at the UTC clock time of `reference_unix_s` (a day run starts at the
/// base scenario's time of day).
pub fn day_at_clock_of(day: Date, reference_unix_s: f64) -> Result<f64, String> {
    if !reference_unix_s.is_finite() {
        return Err(format!("{reference_unix_s} s is not a time"));
    }
    // Unix time has no leap seconds: the UTC clock is the remainder of a day.
    let midnight = unix_of_civil(day.to_datetime(Time::midnight()), 0.0)?;
    Ok(midnight + reference_unix_s.rem_euclid(86_400.0))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(format_utc(d.unix_s), "2024-01-01T00:00:00Z");
        let f = parse_iso8601("2024-06-24T18:00:00+0130", 0.0, None).unwrap();
        assert_eq!(f.unix_s, 1_719_252_000.0 - 5400.0);
    }

    #[test]
    fn rejects_garbage_without_panicking() {
        for s in [
            "",
            "2024-13-01 00:00:00",
            "2024-02-30 00:00:00",
            "2024-01-01 25:00:00",
            "2024/01/01 00:00:00",
            "2024-01-01 00:00:00+1",
            "2024-01-01 00:00:00 UTC",
            "yesterday",
            // Multi-byte characters where the old parser sliced bytes.
            "2024-01-01 00:00:00+1é0",
            "2024-01-01 00:00:00+é",
            "2024-01-é1 00:00:00",
            "2024-01-01T00:00:0é",
            "é024-01-01 00:00:00",
            "2024-01-01 00:00:00\u{0}",
            "2024-01-01",
            "2024-01-01T00:00:00Z[America/Denver]",
            "2024-01-01T00:00:00+23:00",
            "9999-01-01T00:00:00Z",
            "-002024-01-01T00:00:00Z",
        ] {
            assert!(parse_iso8601(s, 0.0, None).is_err(), "{s}");
        }
        assert_eq!(parse_clock("00:00:02").unwrap(), 2.0);
        assert_eq!(parse_clock("23:59:58").unwrap(), 86_398.0);
        for s in ["1:2", "24:30:00", "0é:00:00", "12:00:00+01:00", ""] {
            assert!(parse_clock(s).is_err(), "{s}");
        }
    }

    #[test]
    fn civil_parts_are_checked_before_narrowing() {
        assert_eq!(
            unix_from_civil(2024, 1, 1, 0, 0, 0.0, 0.0).unwrap(),
            1_704_067_200.0
        );
        // A month of 4294967302 once wrapped to June through an `as u32` cast.
        assert!(unix_from_civil(2017, 4_294_967_302, 1, 0, 0, 0.0, 0.0).is_err());
        assert!(unix_from_civil(i64::MAX, 1, 1, 0, 0, 0.0, 0.0).is_err());
        assert!(unix_from_civil(2017, 6, 31, 0, 0, 0.0, 0.0).is_err());
        assert!(unix_from_civil(2017, 6, 1, 24, 0, 0.0, 0.0).is_err());
        assert!(unix_from_civil(2017, 6, 1, 0, 0, 0.0, f64::NAN).is_err());
    }

    #[test]
    fn day_sets_expand_and_refuse_what_they_must() {
        let d = |v: &[&str]| expand_days(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        let days = d(&["2017-06-21", "2017-02-27..2017-03-01", "2016"]).unwrap();
        assert_eq!(days.len(), 1 + 3 + 366);
        assert_eq!(days[0].to_string(), "2017-06-21");
        assert_eq!(days[2].to_string(), "2017-02-28");
        assert_eq!(days[3].to_string(), "2017-03-01");
        assert_eq!(days[4 + 59].to_string(), "2016-02-29");
        for (bad, item) in [
            (vec!["2017-06-21", "2017-06-20..2017-06-22"], 1),
            (vec!["2017-06-30..2017-06-01"], 0),
            (vec!["2017-02-29"], 0),
            (vec!["2017-06-21", "17-06-21"], 1),
            (vec!["1700"], 0),
            (vec!["1800-01-01..2200-12-31"], 0),
            (vec!["2017-06-2é"], 0),
            (vec![""], 0),
        ] {
            let e = d(&bad).unwrap_err();
            assert_eq!(e.0, item, "{bad:?}: {e:?}");
        }
        let noon = unix_from_civil(2017, 1, 1, 6, 45, 0.0, 0.0).unwrap();
        let d0 = Date::new(2017, 6, 21).unwrap();
        assert_eq!(
            day_at_clock_of(d0, noon).unwrap(),
            unix_from_civil(2017, 6, 21, 6, 45, 0.0, 0.0).unwrap()
        );
    }

    #[test]
    fn day_of_year_and_formatting_of_odd_values() {
        assert_eq!(day_of_year(1_704_067_200.0), 1.0);
        assert_eq!(day_of_year(1_704_067_200.0 + 59.5 * 86_400.0), 60.0);
        assert!(format_utc(f64::NAN).contains("not a representable"));
        assert!(format_utc(1e300).contains("not a representable"));
    }
}
