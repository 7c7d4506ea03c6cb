//! The columns figures draw, recorded compactly during a run or read back from a trace CSV.

use crate::error::{Error, ErrorKind, Result};
use crate::plant::Plant;
use crate::sim::{Observer, Row, RunInfo};
use std::path::Path;

/// One supervisor's run, the columns the figures need (f32: drawing needs no more, and a day at
/// 1 s stays a few MB per supervisor; times in f64, since a year at 1 s passes 2^24 s, beyond
/// which f32 cannot tell one second from the next).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Supervisor name.
    pub supervisor: String,
    /// Time after the start, s.
    pub t_s: Vec<f64>,
    /// The reference tracked, kW: the demand, or the export limit in force where that is lower
    /// (NaN without a reference).
    pub demand_kw: Vec<f32>,
    /// Whether the plant had an export limit (so `demand_kw` is the capped reference).
    pub limited: bool,
    /// Plant output, kW.
    pub plant_kw: Vec<f32>,
    /// Wind available, kW.
    pub wind_available_kw: Vec<f32>,
    /// Wind delivered, kW.
    pub wind_kw: Vec<f32>,
    /// Solar available, kW.
    pub solar_available_kw: Vec<f32>,
    /// Solar delivered, kW.
    pub solar_kw: Vec<f32>,
    /// Battery power, kW (+ discharging).
    pub battery_kw: Vec<f32>,
    /// State of charge.
    pub soc: Vec<f32>,
    /// Ambient wind speed, m/s.
    pub wind_speed_mps: Vec<f32>,
    /// Direct normal irradiance, W/m².
    pub dni_w_m2: Vec<f32>,
    /// Angle of incidence on the array, degrees (NaN while the sun is down or without PV).
    pub aoi_deg: Vec<f32>,
    /// Supervisor compute time of the decision at this step, µs (NaN when it did not decide).
    pub compute_us: Vec<f32>,
}

impl Series {
    /// An empty series for `supervisor`.
    pub fn new(supervisor: &str) -> Self {
        Series {
            supervisor: supervisor.to_string(),
            ..Default::default()
        }
    }

    /// Steps recorded.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// The legend of the reference line: the demand, or the demand capped at the export limit.
    pub fn reference_label(&self) -> String {
        if self.limited {
            "reference (demand capped at the export limit)".into()
        } else {
            "demand".into()
        }
    }

    /// Tracking error plant − reference, kW, at step `i`.
    pub fn error_kw(&self, i: usize) -> f32 {
        self.plant_kw[i] - self.demand_kw[i]
    }

    /// Reads the columns from a trace written by the runner: Parquet for a `.parquet` path,
    /// CSV otherwise.
    pub fn read_trace(path: &Path, supervisor: &str) -> Result<Series> {
        if path.extension().is_some_and(|e| e == "parquet") {
            return Self::read_parquet(path, supervisor);
        }
        Self::read_csv(path, supervisor)
    }

    /// [`Self::read_trace`] of a Parquet trace: the same columns, null cells as NaN.
    fn read_parquet(path: &Path, supervisor: &str) -> Result<Series> {
        let names: Vec<&str> = REQUIRED
            .iter()
            .chain(&[
                "wind_speed_mps",
                "dni_w_m2",
                "aoi_deg",
                "compute_us",
                "demand_kw",
                "poi_limit_kw",
            ])
            .copied()
            .collect();
        let mut cols = crate::sim::parquet::read_numbers(path, &names)?;
        let mut s = Series::new(supervisor);
        let mut get64 = |i: usize| -> Result<Vec<f64>> {
            match cols[i].take() {
                Some(v) => Ok(v),
                None if i < REQUIRED.len() + 5 => Err(Error::new(
                    ErrorKind::MissingColumn,
                    format!("the trace has no column `{}`", names[i]),
                )
                .in_file(path)
                .with_field(names[i])),
                None => Ok(Vec::new()),
            }
        };
        s.t_s = get64(0)?;
        // Powers held as f32 for the figures, as the CSV reader holds them; a finite value
        // beyond f32's range is refused rather than drawn as infinite.
        let mut get = |i: usize| -> Result<Vec<f32>> {
            let v = get64(i)?;
            if let Some(x) = v
                .iter()
                .find(|x| x.is_finite() && !(**x as f32).is_finite())
            {
                return Err(Error::new(
                    ErrorKind::OutOfRange,
                    format!(
                        "column `{}`: {x:e} is beyond the ±3.4e38 a figure holds",
                        names[i]
                    ),
                )
                .in_file(path)
                .with_field(names[i]));
            }
            Ok(v.into_iter().map(|x| x as f32).collect())
        };
        s.plant_kw = get(1)?;
        s.wind_available_kw = get(2)?;
        s.wind_kw = get(3)?;
        s.solar_available_kw = get(4)?;
        s.solar_kw = get(5)?;
        s.battery_kw = get(6)?;
        s.soc = get(7)?;
        s.wind_speed_mps = get(8)?;
        s.dni_w_m2 = get(9)?;
        s.aoi_deg = get(10)?;
        s.compute_us = get(11)?;
        s.demand_kw = get(12)?;
        let limit = get(13)?;
        // A file whose columns disagree in length is refused before a figure indexes it.
        let n = s.t_s.len();
        for (i, len) in [
            s.plant_kw.len(),
            s.wind_available_kw.len(),
            s.wind_kw.len(),
            s.solar_available_kw.len(),
            s.solar_kw.len(),
            s.battery_kw.len(),
            s.soc.len(),
            s.wind_speed_mps.len(),
            s.dni_w_m2.len(),
            s.aoi_deg.len(),
            s.compute_us.len(),
            s.demand_kw.len(),
            if limit.is_empty() { n } else { limit.len() },
        ]
        .into_iter()
        .enumerate()
        {
            if len != n {
                return Err(Error::new(
                    ErrorKind::Coverage,
                    format!("column `{}` has {len} rows, `t_s` {n}", names[i + 1]),
                )
                .in_file(path)
                .with_field(names[i + 1]));
            }
        }
        for (d, l) in s.demand_kw.iter_mut().zip(&limit) {
            if !l.is_nan() {
                s.limited = true;
                *d = if d.is_nan() { *l } else { d.min(*l) };
            }
        }
        // NaN times fail too (`partial_cmp` is not `Greater` for them).
        let increasing = |w: &[f64]| w[1].partial_cmp(&w[0]) == Some(std::cmp::Ordering::Greater);
        if let Some(i) = s.t_s.windows(2).position(|w| !increasing(w)) {
            return Err(Error::new(
                ErrorKind::TimeNotIncreasing,
                format!("trace times must increase (row {})", i + 2),
            )
            .in_file(path)
            .with_field("t_s"));
        }
        if s.is_empty() {
            return Err(Error::new(ErrorKind::Coverage, "the trace has no rows").in_file(path));
        }
        Ok(s)
    }

    /// [`Self::read_trace`] of a CSV trace.
    fn read_csv(path: &Path, supervisor: &str) -> Result<Series> {
        let t = crate::data::CsvTable::read(path, 0)?;
        let col = |name: &str| t.column(name);
        let required = REQUIRED;
        let mut s = Series::new(supervisor);
        let t_s = t.numbers(col("t_s")?)?;
        let mut req: Vec<Vec<f32>> = Vec::new();
        for name in &required[1..] {
            req.push(
                t.numbers(col(name)?)?
                    .into_iter()
                    .map(|v| v as f32)
                    .collect(),
            );
        }
        // Optional columns: empty cells (no decision, no sun) become NaN.
        let optional = |name: &str| -> Result<Vec<f32>> {
            let c = col(name)?;
            let lines = t.lines();
            t.strings(c)
                .iter()
                .zip(lines)
                .map(|(cell, line)| {
                    let cell = cell.trim();
                    if cell.is_empty() || cell.eq_ignore_ascii_case("nan") {
                        Ok(f32::NAN)
                    } else {
                        cell.parse::<f32>().map_err(|_| {
                            Error::new(ErrorKind::NonNumeric, format!("not a number: {cell:?}"))
                                .in_file(path)
                                .at_line(line)
                                .with_field(name)
                        })
                    }
                })
                .collect()
        };
        s.wind_speed_mps = optional("wind_speed_mps")?;
        s.dni_w_m2 = optional("dni_w_m2")?;
        s.aoi_deg = optional("aoi_deg")?;
        s.compute_us = optional("compute_us")?;
        // Empty in a run without a reference; under an export limit the reference is the
        // lower of the demand and the limit in force (a trace from before the limit column
        // has no limit).
        s.demand_kw = optional("demand_kw")?;
        if t.has_column("poi_limit_kw") {
            for (d, l) in s.demand_kw.iter_mut().zip(optional("poi_limit_kw")?) {
                if !l.is_nan() {
                    s.limited = true;
                    *d = if d.is_nan() { l } else { d.min(l) };
                }
            }
        }
        let mut it = req.into_iter();
        let mut next = || it.next().unwrap_or_default();
        s.t_s = t_s;
        s.plant_kw = next();
        s.wind_available_kw = next();
        s.wind_kw = next();
        s.solar_available_kw = next();
        s.solar_kw = next();
        s.battery_kw = next();
        s.soc = next();
        if let Some(i) = s.t_s.windows(2).position(|w| w[1] <= w[0]) {
            return Err(
                Error::new(ErrorKind::TimeNotIncreasing, "trace times must increase")
                    .in_file(path)
                    .at_line(t.lines()[i + 1])
                    .with_field("t_s"),
            );
        }
        if s.is_empty() {
            return Err(Error::new(ErrorKind::Coverage, "the trace has no rows").in_file(path));
        }
        Ok(s)
    }
}

/// The columns a trace must have for the figures, in the order [`Series::read_trace`] reads them.
const REQUIRED: [&str; 8] = [
    "t_s",
    "plant_kw",
    "wind_available_kw",
    "wind_kw",
    "solar_available_kw",
    "solar_kw",
    "battery_kw",
    "soc",
];

/// An [`Observer`] that records a [`Series`].
#[derive(Debug, Clone, Default)]
pub struct SeriesRecorder {
    /// What was recorded.
    pub series: Series,
}

impl SeriesRecorder {
    /// A recorder for `supervisor`.
    pub fn new(supervisor: &str) -> Self {
        SeriesRecorder {
            series: Series::new(supervisor),
        }
    }
}

impl Observer for SeriesRecorder {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        let name = std::mem::take(&mut self.series.supervisor);
        self.series = Series::new(&name);
        let n = info.n_steps;
        let s = &mut self.series;
        s.t_s.reserve(n);
        for v in [
            &mut s.demand_kw,
            &mut s.plant_kw,
            &mut s.wind_available_kw,
            &mut s.wind_kw,
            &mut s.solar_available_kw,
            &mut s.solar_kw,
            &mut s.battery_kw,
            &mut s.soc,
            &mut s.wind_speed_mps,
            &mut s.dni_w_m2,
            &mut s.aoi_deg,
            &mut s.compute_us,
        ] {
            v.reserve(n);
        }
        Ok(())
    }

    fn on_step(&mut self, r: &Row, _plant: &Plant) -> Result<()> {
        let s = &mut self.series;
        let p = &r.plant;
        s.t_s.push(r.t_s);
        s.demand_kw.push(r.reference_kw() as f32);
        s.limited |= p.poi_limit_kw.is_some();
        s.plant_kw.push(p.plant_kw as f32);
        s.wind_available_kw.push(p.wind_available_kw as f32);
        s.wind_kw.push(p.wind_kw as f32);
        s.solar_available_kw.push(p.solar_available_kw as f32);
        s.solar_kw.push(p.solar_kw as f32);
        s.battery_kw.push(p.battery_kw as f32);
        s.soc.push(p.soc as f32);
        s.wind_speed_mps.push(r.weather.wind_speed_mps as f32);
        s.dni_w_m2.push(r.weather.dni_w_m2 as f32);
        s.aoi_deg.push(r.aoi_deg as f32);
        s.compute_us.push(if r.decided {
            (r.compute_s * 1e6) as f32
        } else {
            f32::NAN
        });
        Ok(())
    }
}
