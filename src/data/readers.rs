//! Readers for the input formats of `scenarios/data/` (and files like them).
//!
//! Each reader returns a [`TimeSeries`] with fixed column names so the rest of the crate never
//! sees a file's own spelling:
//! - wind: [`COL_WIND_SPEED`] (m/s), [`COL_WIND_DIR`] (deg, meteorological: where it comes from);
//! - weather: [`COL_GHI`], [`COL_DNI`], [`COL_DHI`] (W/m2), [`COL_AIR_TEMP`] (deg C);
//! - regulation: [`COL_SIGNAL`] (-1..1); power: [`COL_POWER`] (kW).

use super::{
    AIR_TEMP_RANGE, CsvTable, IRRADIANCE_RANGE, Range, TimeSeries, WIND_DIR_RANGE, WIND_SPEED_RANGE,
};
use crate::error::{Error, ErrorKind, Result};
use std::path::Path;

/// Column name of wind speed, m/s.
pub const COL_WIND_SPEED: &str = "wind_speed_mps";
/// Column name of wind direction, deg.
pub const COL_WIND_DIR: &str = "wind_dir_deg";
/// Column name of global horizontal irradiance, W/m2.
pub const COL_GHI: &str = "ghi_w_m2";
/// Column name of direct normal irradiance, W/m2.
pub const COL_DNI: &str = "dni_w_m2";
/// Column name of diffuse horizontal irradiance, W/m2.
pub const COL_DHI: &str = "dhi_w_m2";
/// Column name of dry-bulb air temperature, deg C.
pub const COL_AIR_TEMP: &str = "air_temp_c";
/// Column name of the wind speed at the PV array (for its cell temperature), m/s.
pub const COL_ARRAY_WIND: &str = "array_wind_mps";
/// Column name of station pressure, mbar.
pub const COL_PRESSURE: &str = "pressure_mbar";
/// Column name of a normalised regulation signal in [-1, 1].
pub const COL_SIGNAL: &str = "signal";
/// Column name of a power, kW.
pub const COL_POWER: &str = "power_kw";

/// How a time column is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeFormat {
    /// ISO-8601 stamps; `override_offset_s` forces the clock's zone (see [`crate::time::parse_iso8601`]).
    Iso {
        /// Offset assumed for stamps without one, s east of UTC.
        default_offset_s: f64,
        /// Offset that replaces the stamped one, s east of UTC.
        override_offset_s: Option<f64>,
    },
    /// Seconds after a given instant `t0_unix_s`.
    SecondsFrom {
        /// The instant of time 0, Unix seconds.
        t0_unix_s: f64,
    },
}

impl TimeFormat {
    /// ISO stamps read as written (UTC when they carry no offset).
    pub const ISO_UTC: TimeFormat = TimeFormat::Iso {
        default_offset_s: 0.0,
        override_offset_s: None,
    };
}

/// Parses the time column `col` of `t` into Unix seconds.
pub fn parse_times(t: &CsvTable, col: usize, fmt: TimeFormat) -> Result<Vec<f64>> {
    let name = t.header[col].clone();
    let field = if name.is_empty() {
        "time".to_string()
    } else {
        name
    };
    t.iter()
        .map(|(line, cells)| {
            let cell = cells.get(col);
            let loc = |e: Error| e.in_file(&t.path).at_line(line).with_field(field.clone());
            match fmt {
                TimeFormat::Iso {
                    default_offset_s,
                    override_offset_s,
                } => crate::time::parse_iso8601(cell, default_offset_s, override_offset_s)
                    .map(|p| p.unix_s)
                    .map_err(|m| loc(Error::new(ErrorKind::BadTimestamp, m))),
                TimeFormat::SecondsFrom { t0_unix_s } => {
                    let s = super::parse_number(cell, &t.path, line, &field)?;
                    let at = t0_unix_s + s;
                    // The same years an ISO stamp may carry.
                    if !(crate::time::MIN_UNIX_S..crate::time::MAX_UNIX_S).contains(&at) {
                        return Err(loc(Error::new(
                            ErrorKind::BadTimestamp,
                            format!(
                                "{s} s after the anchor falls outside the years {}..={}",
                                crate::time::MIN_YEAR,
                                crate::time::MAX_YEAR
                            ),
                        )));
                    }
                    Ok(at)
                }
            }
        })
        .collect()
}

/// The hycon / Hercules wind CSV: `time_utc, wd_mean, ws_mean`.
pub fn read_wind_hycon(path: &Path) -> Result<TimeSeries> {
    let t = CsvTable::read(path, 0)?;
    let tc = t.column("time_utc")?;
    let wd = t.column("wd_mean")?;
    let ws = t.column("ws_mean")?;
    let times = parse_times(&t, tc, TimeFormat::ISO_UTC)?;
    wind_series(&t, tc, times, ws, wd)
}

/// The WHOC stand-in CSV: `time` (s from `t0_unix_s`), `amr_wind_speed`, `amr_wind_direction`.
pub fn read_wind_whoc(path: &Path, t0_unix_s: f64) -> Result<TimeSeries> {
    let t = CsvTable::read(path, 0)?;
    let tc = t.column("time")?;
    let ws = t.column("amr_wind_speed")?;
    let wd = t.column("amr_wind_direction")?;
    let times = parse_times(&t, tc, TimeFormat::SecondsFrom { t0_unix_s })?;
    wind_series(&t, tc, times, ws, wd)
}

fn wind_series(
    t: &CsvTable,
    tc: usize,
    times: Vec<f64>,
    ws: usize,
    wd: usize,
) -> Result<TimeSeries> {
    TimeSeries::new(
        &t.path,
        &t.header[tc],
        times,
        t.lines(),
        vec![
            (t.header[ws].clone(), t.numbers(ws)?, WIND_SPEED_RANGE),
            (t.header[wd].clone(), t.numbers(wd)?, WIND_DIR_RANGE),
        ],
    )
    .map(|mut s| {
        s.columns[0].0 = COL_WIND_SPEED.into();
        s.columns[1].0 = COL_WIND_DIR.into();
        s
    })
}

/// Column names of a weather CSV, and how its time is written.
#[derive(Debug, Clone)]
pub struct WeatherColumns {
    /// Time column name; `None` means the first column (a pandas index).
    pub time: Option<String>,
    /// Match the names below as case-insensitive substrings rather than exactly.
    pub by_substring: bool,
    /// Global horizontal irradiance column.
    pub ghi: String,
    /// Direct normal irradiance column.
    pub dni: String,
    /// Diffuse horizontal irradiance column.
    pub dhi: String,
    /// Air temperature column.
    pub air_temp: String,
    /// Wind speed column near the array, if the file has one (optional: absent is not an error).
    pub wind: Option<String>,
    /// Station pressure column, mbar, if the file has one (optional).
    pub pressure: Option<String>,
}

impl WeatherColumns {
    /// NREL SRRL BMS exports (`SRRL BMS Global Horizontal Irradiance (W/m²_irr)`, ...).
    pub fn srrl() -> Self {
        WeatherColumns {
            time: Some("Timestamp".into()),
            by_substring: true,
            ghi: "Global Horizontal".into(),
            dni: "Direct Normal".into(),
            dhi: "Diffuse Horizontal".into(),
            air_temp: "Dry Bulb Temperature".into(),
            // Hercules 2.2 passes this column to PVWatts as `wspd`.
            wind: Some("Wind Speed at 19'".into()),
            // BMS exports that include it call it `Station Pressure (mBar)`.
            pressure: Some("Station Pressure".into()),
        }
    }

    /// NSRDB PSM3 names as parsed by pvlib (`GHI`, `DNI`, `DHI`, `Temperature`).
    pub fn nsrdb() -> Self {
        WeatherColumns {
            time: None,
            by_substring: false,
            ghi: "GHI".into(),
            dni: "DNI".into(),
            dhi: "DHI".into(),
            air_temp: "Temperature".into(),
            wind: Some("Wind Speed".into()),
            pressure: Some("Pressure".into()),
        }
    }
}

fn weather_series(
    t: &CsvTable,
    time_name: &str,
    times: Vec<f64>,
    c: &WeatherColumns,
) -> Result<TimeSeries> {
    let find = |n: &str| {
        if c.by_substring {
            t.column_containing(n)
        } else {
            t.column(n)
        }
    };
    let cols = [
        (COL_GHI, find(&c.ghi)?, IRRADIANCE_RANGE),
        (COL_DNI, find(&c.dni)?, IRRADIANCE_RANGE),
        (COL_DHI, find(&c.dhi)?, IRRADIANCE_RANGE),
        (COL_AIR_TEMP, find(&c.air_temp)?, AIR_TEMP_RANGE),
    ];
    let mut cols: Vec<(&str, usize, Range)> = cols.to_vec();
    if let Some(w) = &c.wind
        && let Ok(i) = find(w)
    {
        cols.push((COL_ARRAY_WIND, i, WIND_SPEED_RANGE));
    }
    if let Some(p) = &c.pressure
        && let Ok(i) = find(p)
    {
        cols.push((COL_PRESSURE, i, super::PRESSURE_RANGE));
    }
    let mut data: Vec<(String, Vec<f64>, Range)> = Vec::new();
    for (_, idx, r) in &cols {
        // The file's own column name is used while checking so errors name it.
        data.push((t.header[*idx].clone(), t.numbers(*idx)?, *r));
    }
    let mut s = TimeSeries::new(&t.path, time_name, times, t.lines(), data)?;
    for (i, (name, _, _)) in cols.iter().enumerate() {
        s.columns[i].0 = (*name).to_string();
    }
    Ok(s)
}

/// A weather CSV with an ISO time column (SRRL BMS exports, pvlib's PSM3 exports).
///
/// `override_offset_h` reads the clock in that zone whatever the stamps say: the shipped SRRL
/// file is stamped -06:00 but its irradiance fits the sun only as MST, so scenarios read it with
/// `utc_offset_override_h = -7`.
pub fn read_weather_csv(
    path: &Path,
    columns: &WeatherColumns,
    override_offset_h: Option<f64>,
) -> Result<TimeSeries> {
    let t = CsvTable::read(path, 0)?;
    let tc = match &columns.time {
        Some(n) => t.column(n)?,
        None => 0,
    };
    let fmt = TimeFormat::Iso {
        default_offset_s: 0.0,
        override_offset_s: override_offset_h.map(|h| h * 3600.0),
    };
    let times = parse_times(&t, tc, fmt)?;
    let name = if t.header[tc].is_empty() {
        "time"
    } else {
        t.header[tc].as_str()
    };
    weather_series(&t, name, times, columns)
}

/// Site metadata from the first two lines of a raw NSRDB PSM3 CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Psm3Meta {
    /// Latitude, deg north.
    pub latitude_deg: f64,
    /// Longitude, deg east.
    pub longitude_deg: f64,
    /// Elevation, m.
    pub elevation_m: f64,
    /// The offset of the file's clock, h east of UTC (`Time Zone`).
    pub utc_offset_h: f64,
}

/// A raw NSRDB PSM3 CSV: metadata names on line 1, values on line 2, column names on line 3,
/// then `Year, Month, Day, Hour, Minute, ..., GHI, DNI, DHI, Temperature, ...` rows in the
/// file's local standard time (`Time Zone` from the metadata, or `override_offset_h`).
pub fn read_psm3(path: &Path, override_offset_h: Option<f64>) -> Result<(TimeSeries, Psm3Meta)> {
    let (t, times, meta) = psm_table(path, override_offset_h)?;
    let s = weather_series(&t, "Year..Minute", times, &WeatherColumns::nsrdb())?;
    Ok((s, meta))
}

/// Clear-sky GHI column of an NSRDB year ([`read_nsrdb_year`]), W/m2.
pub const COL_CLEARSKY_GHI: &str = "clearsky_ghi_w_m2";
/// Clear-sky DNI column of an NSRDB year, W/m2.
pub const COL_CLEARSKY_DNI: &str = "clearsky_dni_w_m2";
/// Clear-sky DHI column of an NSRDB year, W/m2.
pub const COL_CLEARSKY_DHI: &str = "clearsky_dhi_w_m2";

/// A raw NSRDB year (PSM3 v3 or PSM4 v4 CSV, the same three-line header; PSM4 orders its
/// columns differently and adds aerosol columns, which are ignored): the weather columns of
/// [`read_psm3`] (`Wind Speed` as the array wind), NSRDB's own clear-sky GHI/DNI/DHI, and the
/// wind speed and direction (NSRDB's wind is MERRA-2's at 2 m above ground). Every column is
/// required, its values checked against its declared range with file, line and column named.
pub fn read_nsrdb_year(
    path: &Path,
    override_offset_h: Option<f64>,
) -> Result<(TimeSeries, Psm3Meta)> {
    let (t, times, meta) = psm_table(path, override_offset_h)?;
    // A year is downscaled interval by interval: its stamps must be evenly spaced.
    if times.len() < 2 {
        return Err(Error::new(
            ErrorKind::InvalidValue,
            "an NSRDB year needs at least two rows",
        )
        .in_file(path)
        .with_field("Year..Minute"));
    }
    let step = times[1] - times[0];
    if !(300.0..=3600.0).contains(&step) {
        return Err(Error::new(
            ErrorKind::OutOfRange,
            format!("an NSRDB year's rows are 5 to 60 min apart, these {step} s"),
        )
        .in_file(path)
        .at_line(t.line(1))
        .with_field("Year..Minute"));
    }
    if let Some(i) = (2..times.len()).find(|&i| (times[i] - times[i - 1] - step).abs() > 1e-6) {
        return Err(Error::new(
            ErrorKind::Gap,
            format!(
                "rows must be evenly spaced ({step} s, as the first two), but this one is {} s after the previous",
                times[i] - times[i - 1]
            ),
        )
        .in_file(path)
        .at_line(t.line(i))
        .with_field("Year..Minute"));
    }
    let mut s = weather_series(&t, "Year..Minute", times, &WeatherColumns::nsrdb())?;
    for required in [COL_ARRAY_WIND, COL_PRESSURE] {
        if !s.has(required) {
            let name = if required == COL_ARRAY_WIND {
                "Wind Speed"
            } else {
                "Pressure"
            };
            return Err(Error::new(
                ErrorKind::MissingColumn,
                format!("an NSRDB year needs the column `{name}`"),
            )
            .in_file(path)
            .at_line(3)
            .with_field(name));
        }
    }
    let extra = [
        (COL_CLEARSKY_GHI, "Clearsky GHI", IRRADIANCE_RANGE),
        (COL_CLEARSKY_DNI, "Clearsky DNI", IRRADIANCE_RANGE),
        (COL_CLEARSKY_DHI, "Clearsky DHI", IRRADIANCE_RANGE),
        (COL_WIND_SPEED, "Wind Speed", WIND_SPEED_RANGE),
        (COL_WIND_DIR, "Wind Direction", WIND_DIR_RANGE),
    ];
    let mut data = Vec::new();
    for (_, name, r) in extra {
        let c = t.column(name)?;
        data.push((t.header[c].clone(), t.numbers(c)?, r));
    }
    let checked = TimeSeries::new(
        path,
        "Year..Minute",
        s.t_unix_s.clone(),
        s.lines.clone(),
        data,
    )?;
    for ((col, _, _), (_, v)) in extra.iter().zip(checked.columns) {
        s.columns.push(((*col).to_string(), v));
    }
    Ok((s, meta))
}

/// An NREL MIDC 1-min export (`DATE (MM/DD/YYYY)`, a clock column named by its zone — `MST`,
/// UTC-7 — then the measured columns): the GHI column whose header contains `ghi_column`
/// (`Global PSP`, `Global Horiz`), as [`COL_GHI`]. Night-time thermopile offsets (small
/// negatives) are clamped to zero as in every irradiance column.
pub fn read_midc(path: &Path, ghi_column: &str) -> Result<TimeSeries> {
    let t = CsvTable::read(path, 0)?;
    let dc = t.column("DATE (MM/DD/YYYY)")?;
    let (tc, offset_s) = match t.column("MST") {
        Ok(c) => (c, -7.0 * 3600.0),
        Err(_) => (t.column("MDT")?, -6.0 * 3600.0),
    };
    let mut times = Vec::with_capacity(t.len());
    for (line, cells) in t.iter() {
        let bad = |m: String, field: &str| {
            Error::new(ErrorKind::BadTimestamp, m)
                .in_file(path)
                .at_line(line)
                .with_field(field.to_string())
        };
        let date: Vec<&str> = cells.get(dc).trim().split('/').collect();
        let clock: Vec<&str> = cells.get(tc).trim().split(':').collect();
        let part = |x: &str, lo: i64, hi: i64, field: &str| -> Result<i64> {
            match x.parse::<i64>() {
                Ok(v) if (lo..=hi).contains(&v) => Ok(v),
                _ => Err(bad(
                    format!("`{x}` is not a whole number in [{lo}, {hi}]"),
                    field,
                )),
            }
        };
        if date.len() != 3 || clock.len() != 2 {
            return Err(bad(
                format!(
                    "expected MM/DD/YYYY and HH:MM, got `{}` `{}`",
                    cells.get(dc),
                    cells.get(tc)
                ),
                &t.header[dc],
            ));
        }
        let dh = t.header[dc].as_str();
        let ch = t.header[tc].as_str();
        let (mo, d, y) = (
            part(date[0], 1, 12, dh)?,
            part(date[1], 1, 31, dh)?,
            part(date[2], 1900, 2200, dh)?,
        );
        let (h, mi) = (part(clock[0], 0, 24, ch)?, part(clock[1], 0, 59, ch)?);
        let ts = crate::time::unix_from_civil(y, mo, d, 0, mi, 0.0, offset_s)
            .map_err(|m| bad(m, dh))?
            + h as f64 * 3600.0;
        times.push(ts);
    }
    let gc = t.column_containing(ghi_column)?;
    let data = vec![(t.header[gc].clone(), t.numbers(gc)?, IRRADIANCE_RANGE)];
    let mut s = TimeSeries::new(path, "DATE (MM/DD/YYYY), MST", times, t.lines(), data)?;
    s.columns[0].0 = COL_GHI.to_string();
    Ok(s)
}

/// The table, row times and site of a raw NSRDB PSM CSV.
fn psm_table(
    path: &Path,
    override_offset_h: Option<f64>,
) -> Result<(CsvTable, Vec<f64>, Psm3Meta)> {
    let text = crate::files::read_to_string(path)?;
    let head: String = text.lines().take(2).collect::<Vec<_>>().join("\n");
    let meta_t = CsvTable::parse(&head, path, 0)?;
    // Each metadata value within its range, named at its own line (the values' line, 2).
    let meta_val = |name: &str, lo: f64, hi: f64| -> Result<f64> {
        let c = meta_t.column(name)?;
        let (line, cells) = (meta_t.line(0), meta_t.row(0));
        let v = super::parse_number(cells.get(c), path, line, name)?;
        crate::error::require_in(name, v, lo, hi).map_err(|e| {
            let mut e = e.in_file(path).at_line(line);
            e.kind = ErrorKind::OutOfRange;
            e
        })
    };
    let meta = Psm3Meta {
        latitude_deg: meta_val("Latitude", -90.0, 90.0)?,
        longitude_deg: meta_val("Longitude", -180.0, 180.0)?,
        elevation_m: meta_val("Elevation", -500.0, 9000.0)?,
        utc_offset_h: meta_val("Time Zone", -14.0, 14.0)?,
    };
    let t = CsvTable::parse(&text, path, 2)?;
    let offset_s = override_offset_h.unwrap_or(meta.utc_offset_h) * 3600.0;
    let cols: Vec<usize> = ["Year", "Month", "Day", "Hour", "Minute"]
        .iter()
        .map(|n| t.column(n))
        .collect::<Result<_>>()?;
    // The clock parts' own ranges, checked on the parsed value before any conversion.
    const PARTS: [(f64, f64); 5] = [
        (crate::time::MIN_YEAR as f64, crate::time::MAX_YEAR as f64),
        (1.0, 12.0),
        (1.0, 31.0),
        (0.0, 23.0),
        (0.0, 59.0),
    ];
    let mut times = Vec::with_capacity(t.len());
    for (line, cells) in t.iter() {
        let mut v = [0i64; 5];
        for (k, &c) in cols.iter().enumerate() {
            let x = super::parse_number(cells.get(c), path, line, &t.header[c])?;
            let (lo, hi) = PARTS[k];
            if x.fract() != 0.0 || !(lo..=hi).contains(&x) {
                return Err(Error::new(
                    ErrorKind::BadTimestamp,
                    format!(
                        "{} must be a whole number in [{lo}, {hi}], got {}",
                        t.header[c],
                        crate::error::short(x)
                    ),
                )
                .in_file(path)
                .at_line(line)
                .with_field(t.header[c].clone()));
            }
            // Whole and non-negative by the check above; beyond i64 it saturates, and the
            // calendar then refuses it (no part is narrowed unchecked).
            v[k] = crate::num::saturating_i64(x);
        }
        let ts = crate::time::unix_from_civil(v[0], v[1], v[2], v[3], v[4], 0.0, offset_s)
            .map_err(|m| {
                Error::new(ErrorKind::BadTimestamp, m)
                    .in_file(path)
                    .at_line(line)
                    .with_field("Year..Minute")
            })?;
        times.push(ts);
    }
    Ok((t, times, meta))
}

/// Which day column of a REG-A file to use.
#[derive(Debug, Clone, PartialEq)]
pub enum RegaColumn {
    /// The column whose header is exactly this text.
    Name(String),
    /// The n-th day column (0-based, not counting the time column).
    Index(usize),
}

/// A REG-A-style regulation file: first column `HH:MM:SS` clock times (2-s rows), then one
/// column per day with values in [-1, 1]. Times are placed on the day starting at `day_start_unix_s`.
pub fn read_rega(path: &Path, column: &RegaColumn, day_start_unix_s: f64) -> Result<TimeSeries> {
    let t = CsvTable::read(path, 0)?;
    if t.header.len() < 2 {
        return Err(Error::new(
            ErrorKind::MissingColumn,
            "needs a time column and at least one day column",
        )
        .in_file(path)
        .at_line(t.header_line)
        .with_field("day column"));
    }
    let col = match column {
        RegaColumn::Name(n) => t.column(n)?,
        RegaColumn::Index(i) => {
            if 1 + i >= t.header.len() {
                return Err(Error::new(
                    ErrorKind::MissingColumn,
                    format!("day column {i} requested, file has {}", t.header.len() - 1),
                )
                .in_file(path)
                .at_line(1));
            }
            1 + i
        }
    };
    let mut times = Vec::with_capacity(t.len());
    for (line, cells) in t.iter() {
        let s = crate::time::parse_clock(cells.get(0)).map_err(|m| {
            Error::new(ErrorKind::BadTimestamp, m)
                .in_file(path)
                .at_line(line)
                .with_field(t.header[0].clone())
        })?;
        times.push(day_start_unix_s + s);
    }
    // A tiny tolerance: published files round to 6 decimals.
    let r = Range::of(&crate::limits::REGULATION_SIGNAL);
    let mut s = TimeSeries::new(
        path,
        &t.header[0],
        times,
        t.lines(),
        vec![(t.header[col].clone(), t.numbers(col)?, r)],
    )?;
    for v in s.columns[0].1.iter_mut() {
        *v = v.clamp(-1.0, 1.0);
    }
    s.columns[0].0 = COL_SIGNAL.into();
    Ok(s)
}

/// A power CSV such as hycon's `plant_power_reference.csv`: a time column and a kW column.
pub fn read_power_csv(
    path: &Path,
    time_column: &str,
    power_column: &str,
    fmt: TimeFormat,
    range: Range,
) -> Result<TimeSeries> {
    let t = CsvTable::read(path, 0)?;
    let tc = t.column(time_column)?;
    let pc = t.column(power_column)?;
    let times = parse_times(&t, tc, fmt)?;
    let mut s = TimeSeries::new(
        path,
        time_column,
        times,
        t.lines(),
        vec![(power_column.to_string(), t.numbers(pc)?, range)],
    )?;
    s.columns[0].0 = COL_POWER.into();
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A file in this test process's directory (unique per process; kept small: a few CSVs).
    fn tmp(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hwb_readers_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn hycon_wind_reads() {
        let p = tmp(
            "w.csv",
            "time_utc,wd_mean,ws_mean\n2018-05-10T12:31:00.000000Z,165.2,8.05\n2018-05-10T12:31:00.500000Z,165.0,8.09\n",
        );
        let s = read_wind_hycon(&p).unwrap();
        assert_eq!(s.get(COL_WIND_SPEED).unwrap(), &[8.05, 8.09]);
        assert_eq!(s.t_unix_s[1] - s.t_unix_s[0], 0.5);
    }

    #[test]
    fn srrl_override_shifts_one_hour() {
        let text = "Timestamp,SRRL BMS Global Horizontal Irradiance (W/m²_irr),SRRL BMS Direct Normal Irradiance (W/m²_irr),SRRL BMS Diffuse Horizontal Irradiance (W/m²_irr),SRRL BMS Dry Bulb Temperature (°C)\n2024-06-24 11:00:00-06:00,600,300,300,30\n2024-06-24 11:00:01-06:00,601,301,300,30\n";
        let p = tmp("s.csv", text);
        let a = read_weather_csv(&p, &WeatherColumns::srrl(), None).unwrap();
        let b = read_weather_csv(&p, &WeatherColumns::srrl(), Some(-7.0)).unwrap();
        assert_eq!(b.t_unix_s[0] - a.t_unix_s[0], 3600.0);
        assert_eq!(a.get(COL_DNI).unwrap(), &[300.0, 301.0]);
    }

    #[test]
    fn rega_rejects_out_of_band() {
        let p = tmp("r.csv", "Time,d1\n00:00:00,0.5\n00:00:02,1.5\n");
        let e = read_rega(&p, &RegaColumn::Index(0), 0.0).unwrap_err();
        assert_eq!(
            (e.kind, e.line, e.field.as_deref()),
            (ErrorKind::OutOfRange, Some(3), Some("d1"))
        );
    }
}

/// One month of a BSRN station-to-archive file's basic measurements (logical record LR0100):
/// 1-min means of GHI, DNI and DHI, W/m2, with missing minutes (`-999`) as NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct BsrnMonth {
    /// Latitude, deg north.
    pub latitude_deg: f64,
    /// Longitude, deg east.
    pub longitude_deg: f64,
    /// Elevation, m.
    pub elevation_m: f64,
    /// Start of each minute, Unix s (UTC).
    pub t_unix_s: Vec<f64>,
    /// GHI, W/m2 (NaN where missing).
    pub ghi_w_m2: Vec<f64>,
    /// DNI, W/m2 (NaN where missing).
    pub dni_w_m2: Vec<f64>,
    /// DHI, W/m2 (NaN where missing).
    pub dhi_w_m2: Vec<f64>,
}

/// Reads a BSRN station-to-archive file (as pvlib's `read_bsrn` does): the month and year from
/// record U0001, the station's position from U0004 (latitude + 90, longitude + 180, elevation),
/// and the LR0100 minutes after `*U0100`, two lines per minute (`day minute GHI std min max
/// DNI std min max` / `DHI std min max LWD std min max T RH p`). Errors name file, line, field.
pub fn read_bsrn_lr0100(path: &Path) -> Result<BsrnMonth> {
    let text = crate::files::read_to_string(path)?;
    let lines: Vec<&str> = text.lines().collect();
    let bad = |line: usize, field: &str, m: String| {
        Error::new(ErrorKind::InvalidValue, m)
            .in_file(path)
            .at_line(line + 1)
            .with_field(field.to_string())
    };
    let numbers = |line: usize, field: &str| -> Result<Vec<f64>> {
        lines[line]
            .split_whitespace()
            .map(|c| super::parse_number(c, path, line + 1, field))
            .collect()
    };
    let find = |tag: &str| -> Result<usize> {
        lines
            .iter()
            .position(|l| l.trim_end() == tag)
            .ok_or_else(|| {
                Error::new(ErrorKind::MissingColumn, format!("no record `{tag}`"))
                    .in_file(path)
                    .with_field(tag.to_string())
            })
    };
    let u1 = find("*U0001")?;
    let head = numbers((u1 + 1).min(lines.len() - 1), "U0001")?;
    if head.len() < 3 {
        return Err(bad(u1 + 1, "U0001", "expected `station month year`".into()));
    }
    let (month, year) = (head[1], head[2]);
    if month.fract() != 0.0
        || !(1.0..=12.0).contains(&month)
        || year.fract() != 0.0
        || !(1900.0..=2200.0).contains(&year)
    {
        return Err(bad(
            u1 + 1,
            "U0001",
            format!("month {month} / year {year} out of range"),
        ));
    }
    let month0 = crate::time::unix_from_civil(
        crate::num::saturating_i64(year),
        crate::num::saturating_i64(month),
        1,
        0,
        0,
        0.0,
        0.0,
    )
    .map_err(|m| bad(u1 + 1, "U0001", m))?;
    let u4 = find("*U0004")?;
    // The position line: the first after U0004 with three or more numbers and a latitude code.
    let pos = (u4 + 1..(u4 + 8).min(lines.len()))
        .find_map(|i| {
            let v: Vec<f64> = lines[i]
                .split_whitespace()
                .filter_map(|c| c.parse().ok())
                .collect();
            (v.len() >= 3
                && (0.0..=180.0).contains(&v[0])
                && (0.0..=360.0).contains(&v[1])
                && lines[i].contains('.'))
            .then_some(v)
        })
        .ok_or_else(|| bad(u4, "U0004", "no station position line".into()))?;
    let (lat, lon, elev) = (pos[0] - 90.0, pos[1] - 180.0, pos[2]);
    if !(-500.0..=9000.0).contains(&elev) {
        return Err(bad(u4, "U0004", format!("elevation {elev} m out of range")));
    }
    let start = find("*U0100")? + 1;
    let mut out = BsrnMonth {
        latitude_deg: lat,
        longitude_deg: lon,
        elevation_m: elev,
        t_unix_s: Vec::new(),
        ghi_w_m2: Vec::new(),
        dni_w_m2: Vec::new(),
        dhi_w_m2: Vec::new(),
    };
    let value = |v: f64, line: usize, field: &str| -> Result<f64> {
        if v <= -999.0 {
            return Ok(f64::NAN);
        }
        let r = IRRADIANCE_RANGE;
        if v < r.clamp_below.unwrap_or(r.min) || v > r.max {
            return Err(Error::new(
                ErrorKind::OutOfRange,
                format!("must lie in [{}, {}] W/m2, got {v}", r.min, r.max),
            )
            .in_file(path)
            .at_line(line + 1)
            .with_field(field.to_string()));
        }
        Ok(v.max(0.0))
    };
    let mut i = start;
    while i < lines.len() && !lines[i].starts_with('*') {
        if lines[i].trim().is_empty() {
            i += 1;
            continue;
        }
        if i + 1 >= lines.len() {
            return Err(bad(i, "LR0100", "a minute's second line is missing".into()));
        }
        let a = numbers(i, "LR0100")?;
        let b = numbers(i + 1, "LR0100")?;
        if a.len() < 10 || b.len() < 4 {
            return Err(bad(
                i,
                "LR0100",
                format!(
                    "expected 10 and 11 numbers, got {} and {}",
                    a.len(),
                    b.len()
                ),
            ));
        }
        let (day, minute) = (a[0], a[1]);
        if day.fract() != 0.0
            || !(1.0..=31.0).contains(&day)
            || minute.fract() != 0.0
            || !(0.0..=1439.0).contains(&minute)
        {
            return Err(bad(
                i,
                "day, minute",
                format!("day {day} minute {minute} out of range"),
            ));
        }
        let t = month0 + (day - 1.0) * 86_400.0 + minute * 60.0;
        if out.t_unix_s.last().is_some_and(|&p| t <= p) {
            return Err(
                Error::new(ErrorKind::TimeNotIncreasing, "minutes must increase")
                    .in_file(path)
                    .at_line(i + 1)
                    .with_field("day, minute"),
            );
        }
        out.t_unix_s.push(t);
        out.ghi_w_m2.push(value(a[2], i, "GHI")?);
        out.dni_w_m2.push(value(a[6], i, "DNI")?);
        out.dhi_w_m2.push(value(b[0], i + 1, "DHI")?);
        i += 2;
    }
    if out.t_unix_s.is_empty() {
        return Err(bad(start - 1, "LR0100", "no minutes".into()));
    }
    Ok(out)
}
