//! What planners may know about the future: forecasts of the weather and of the demand.
//!
//! A forecast never exposes the plant's internal state (wakes, the PV chain, the true
//! available power); planners turn forecast *weather* into available power with their own
//! simplified models. The one exception is [`OracleForecast`], clearly labelled: it hands the
//! planner the plant's own available power under perfect weather, to bound what open-loop
//! planning can achieve. It is never a default.

pub use crate::config::{DemandForecast, ForecastSpec, NoiseParams};
use crate::config::{Scenario, SupervisorEntry};
use crate::data::CsvTable;
use crate::error::{Error, ErrorKind, Result};
use crate::rng::Rng;
use crate::window::Inputs;
pub use crate::window::Weather;

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::Path;

/// A source of forecasts. Times are seconds after the run's start.
pub trait Forecast {
    /// Short name for traces (`perfect`, `persistence`, ...).
    fn name(&self) -> &str;
    /// The weather forecast issued at `issued_s` for time `at_s` (>= `issued_s`).
    fn weather(&self, issued_s: f64, at_s: f64) -> Weather;
    /// The demand forecast issued at `issued_s` for time `at_s`, kW.
    fn demand_kw(&self, issued_s: f64, at_s: f64) -> f64;
    /// The lowest dynamic export limit the operator's schedule sets over `[from_s, to_s)`, kW
    /// (`+inf`: none; the static `[plant]` limit applies regardless). A schedule is published
    /// ahead, so every forecast gives it as it is.
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64;
    /// The plant's own available power (wind, solar) at `at_s`, kW — only the oracle knows it.
    fn oracle_available_kw(&self, _at_s: f64) -> Option<(f64, f64)> {
        None
    }
}

fn truth_weather(x: &Inputs, at_s: f64) -> Weather {
    let k = crate::num::floor_index((at_s / x.dt_s).round(), x.n.saturating_sub(1));
    // (A direction read outside the window is counted by the interpolations below: the same
    // `at_s`, and `k` is one of the two steps around it.)
    Weather {
        wind_speed_mps: x.sample(&x.wind_speed_mps, at_s),
        // Direction is taken at the nearest sample rather than interpolated across 360.
        wind_dir_deg: x
            .wind_dir_deg
            .get(k.saturating_sub(x.k0).min(x.len().saturating_sub(1)))
            .copied()
            .unwrap_or(270.0),
        ghi_w_m2: x.sample(&x.ghi_w_m2, at_s),
        dni_w_m2: x.sample(&x.dni_w_m2, at_s),
        dhi_w_m2: x.sample(&x.dhi_w_m2, at_s),
        air_temp_c: x.sample(&x.air_temp_c, at_s),
    }
}

/// The true weather and demand (the resource, not the plant's response to it).
#[derive(Debug, Clone, Copy)]
pub struct PerfectForecast<'a> {
    inputs: &'a Inputs,
}

impl<'a> PerfectForecast<'a> {
    /// A perfect forecast of `inputs`.
    pub fn new(inputs: &'a Inputs) -> Self {
        PerfectForecast { inputs }
    }
}

impl Forecast for PerfectForecast<'_> {
    fn name(&self) -> &str {
        "perfect"
    }
    fn weather(&self, _issued_s: f64, at_s: f64) -> Weather {
        truth_weather(self.inputs, at_s)
    }
    fn demand_kw(&self, _issued_s: f64, at_s: f64) -> f64 {
        self.inputs.sample(&self.inputs.demand_kw, at_s)
    }
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64 {
        self.inputs.poi_limit_min(from_s, to_s)
    }
}

/// Persistence: the weather measured at the issue time is held for every lead.
#[derive(Debug, Clone, Copy)]
pub struct PersistenceForecast<'a> {
    inputs: &'a Inputs,
    demand: DemandForecast,
}

impl<'a> PersistenceForecast<'a> {
    /// Persistence of `inputs`' weather; the demand as `demand` says.
    pub fn new(inputs: &'a Inputs, demand: DemandForecast) -> Self {
        PersistenceForecast { inputs, demand }
    }
}

fn demand_of(x: &Inputs, mode: DemandForecast, issued_s: f64, at_s: f64) -> f64 {
    match mode {
        DemandForecast::Perfect => x.sample(&x.demand_kw, at_s),
        DemandForecast::Persistence => x.sample(&x.demand_kw, issued_s),
    }
}

impl Forecast for PersistenceForecast<'_> {
    fn name(&self) -> &str {
        "persistence"
    }
    fn weather(&self, issued_s: f64, _at_s: f64) -> Weather {
        truth_weather(self.inputs, issued_s)
    }
    fn demand_kw(&self, issued_s: f64, at_s: f64) -> f64 {
        demand_of(self.inputs, self.demand, issued_s, at_s)
    }
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64 {
        self.inputs.poi_limit_min(from_s, to_s)
    }
}

/// Noisy: the true resource times `exp(bias + e(lead))`, with `e` an AR(1) process along the
/// lead time that starts at 0 for zero lead, has correlation time `tau`, and is scaled so its
/// standard deviation at one hour is `spread_1h`: `sd(L) = s_inf sqrt(1 - exp(-2 L / tau))`.
/// Wind speed and irradiance (DNI, DHI, GHI together, so the sky stays consistent) get
/// independent paths; temperature and direction are taken as true. Each issue time draws its
/// own paths from a sub-stream of the seed named by the issue time, so results do not depend
/// on the order in which a planner asks.
pub struct NoisyForecast<'a> {
    inputs: &'a Inputs,
    p: NoiseParams,
    seed: u64,
    sigma_inf: f64,
    cache: RefCell<Option<FactorPaths>>,
}

/// The AR(1) log-error paths along the lead grid of one issue time, extended on demand.
struct FactorPaths {
    key: i64,
    wind: Rng,
    sun: Rng,
    w: Vec<f64>,
    s: Vec<f64>,
}

impl<'a> NoisyForecast<'a> {
    /// A noisy forecast of `inputs` with parameters `p` and master seed `seed`.
    pub fn new(inputs: &'a Inputs, p: NoiseParams, seed: u64) -> Self {
        let frac = 1.0 - (-2.0 * 3600.0 / p.correlation_time_s).exp();
        NoisyForecast {
            inputs,
            sigma_inf: p.spread_1h / frac.sqrt(),
            p,
            seed: seed.wrapping_add(p.seed_offset),
            cache: RefCell::new(None),
        }
    }

    /// The multiplicative errors (wind, irradiance) of the forecast issued at `issued_s` for `at_s`.
    pub fn factors(&self, issued_s: f64, at_s: f64) -> (f64, f64) {
        let lead = (at_s - issued_s).max(0.0);
        let x = lead / self.p.resolution_s;
        let i = crate::num::floor_index(x, crate::config::MAX_STEPS);
        let key = crate::num::saturating_i64((issued_s * 1000.0).round());
        let mut slot = self.cache.borrow_mut();
        if slot.as_ref().is_none_or(|c| c.key != key) {
            // Each issue time has its own substreams, so values do not depend on the order in
            // which issue times are asked for; one slot suffices because planners ask for one
            // issue time at a time (memory stays bounded on year-long runs).
            *slot = Some(FactorPaths {
                key,
                wind: Rng::substream(self.seed, &format!("forecast.noisy.wind.{key}")),
                sun: Rng::substream(self.seed, &format!("forecast.noisy.sun.{key}")),
                w: vec![0.0],
                s: vec![0.0],
            });
        }
        let c = slot.as_mut().expect("just filled");
        let phi = (-self.p.resolution_s / self.p.correlation_time_s).exp();
        let innov = self.sigma_inf * (1.0 - phi * phi).sqrt();
        while c.w.len() < i + 2 {
            let (xw, xs) = (c.w[c.w.len() - 1], c.s[c.s.len() - 1]);
            c.w.push(phi * xw + innov * c.wind.normal());
            c.s.push(phi * xs + innov * c.sun.normal());
        }
        let f = x - i as f64;
        let at = |v: &[f64]| v[i] + (v[i + 1] - v[i]) * f;
        (
            (self.p.bias + at(&c.w)).exp(),
            (self.p.bias + at(&c.s)).exp(),
        )
    }
}

impl Forecast for NoisyForecast<'_> {
    fn name(&self) -> &str {
        "noisy"
    }
    fn weather(&self, issued_s: f64, at_s: f64) -> Weather {
        let mut w = truth_weather(self.inputs, at_s);
        let (fw, fs) = self.factors(issued_s, at_s);
        w.wind_speed_mps *= fw;
        w.ghi_w_m2 = (w.ghi_w_m2 * fs).min(1500.0);
        w.dni_w_m2 = (w.dni_w_m2 * fs).min(1500.0);
        w.dhi_w_m2 = (w.dhi_w_m2 * fs).min(1500.0);
        w
    }
    fn demand_kw(&self, issued_s: f64, at_s: f64) -> f64 {
        demand_of(self.inputs, self.p.demand, issued_s, at_s)
    }
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64 {
        self.inputs.poi_limit_min(from_s, to_s)
    }
}

/// Forecast values from a CSV (a day-ahead forecast issued once): `time_utc` and any of
/// `wind_speed_mps, wind_dir_deg, ghi_w_m2, dni_w_m2, dhi_w_m2, air_temp_c, demand_kw`;
/// missing columns fall back to the truth.
pub struct FileForecast<'a> {
    inputs: &'a Inputs,
    data: std::sync::Arc<FileForecastData>,
}

/// The values of a forecast file, read once (a streamed run shares them between its windows).
#[derive(Debug)]
pub struct FileForecastData {
    t_s: Vec<f64>,
    cols: HashMap<&'static str, Vec<f64>>,
}

const FILE_COLUMNS: [&str; 7] = [
    "wind_speed_mps",
    "wind_dir_deg",
    "ghi_w_m2",
    "dni_w_m2",
    "dhi_w_m2",
    "air_temp_c",
    "demand_kw",
];

impl<'a> FileForecast<'a> {
    /// Reads `path`; times must cover the run.
    pub fn read(inputs: &'a Inputs, path: &Path) -> Result<Self> {
        Ok(Self::with_data(
            inputs,
            std::sync::Arc::new(Self::read_data(inputs, path)?),
        ))
    }

    /// A forecast of `inputs` from values already read.
    pub fn with_data(inputs: &'a Inputs, data: std::sync::Arc<FileForecastData>) -> Self {
        FileForecast { inputs, data }
    }

    /// Reads and checks `path` for a run of `inputs` (start and length).
    pub fn read_data(inputs: &Inputs, path: &Path) -> Result<FileForecastData> {
        let t = CsvTable::read(path, 0)?;
        let times =
            crate::data::parse_times(&t, t.column("time_utc")?, crate::data::TimeFormat::ISO_UTC)?;
        let t_s: Vec<f64> = times.iter().map(|u| u - inputs.t0_unix_s).collect();
        let lines = t.lines();
        for i in 1..t_s.len() {
            if t_s[i] <= t_s[i - 1] {
                return Err(Error::new(
                    ErrorKind::TimeNotIncreasing,
                    "forecast times must increase",
                )
                .in_file(path)
                .at_line(lines[i])
                .with_field("time_utc"));
            }
        }
        let end = inputs.n as f64 * inputs.dt_s;
        if t_s.first().copied().unwrap_or(f64::INFINITY) > 0.0
            || t_s.last().copied().unwrap_or(0.0) < end - inputs.dt_s
        {
            return Err(
                Error::new(ErrorKind::Coverage, "the forecast does not cover the run")
                    .in_file(path)
                    .with_field("time_utc"),
            );
        }
        let mut cols = HashMap::new();
        for name in FILE_COLUMNS {
            if let Ok(c) = t.column(name) {
                let v = t.numbers(c)?;
                // The same declared ranges the weather readers enforce.
                let limit = match name {
                    "wind_speed_mps" => &crate::limits::WIND_SPEED,
                    "wind_dir_deg" => &crate::limits::WIND_DIR,
                    "ghi_w_m2" | "dni_w_m2" | "dhi_w_m2" => &crate::limits::IRRADIANCE,
                    "air_temp_c" => &crate::limits::AIR_TEMP,
                    _ => &crate::limits::DEMAND,
                };
                for (x, line) in v.iter().zip(&lines) {
                    limit
                        .check(name, *x)
                        .map_err(|e| e.in_file(path).at_line(*line))?;
                }
                // A forecast never sees the night offsets the readers clamp away.
                let v: Vec<f64> = if std::ptr::eq(limit, &crate::limits::IRRADIANCE) {
                    v.into_iter().map(|x| x.max(0.0)).collect()
                } else {
                    v
                };
                cols.insert(name, v);
            }
        }
        if cols.is_empty() {
            return Err(Error::new(
                ErrorKind::MissingColumn,
                format!(
                    "no forecast columns (expected any of {})",
                    FILE_COLUMNS.join(", ")
                ),
            )
            .in_file(path)
            .at_line(1));
        }
        Ok(FileForecastData { t_s, cols })
    }

    fn get(&self, name: &str, at_s: f64) -> Option<f64> {
        let v = self.data.cols.get(name)?;
        Some(crate::interp::interp_table(
            &self.data.t_s,
            v,
            at_s,
            v[0],
            v[v.len() - 1],
        ))
    }
}

impl Forecast for FileForecast<'_> {
    fn name(&self) -> &str {
        "file"
    }
    fn weather(&self, _issued_s: f64, at_s: f64) -> Weather {
        let t = truth_weather(self.inputs, at_s);
        Weather {
            wind_speed_mps: self.get("wind_speed_mps", at_s).unwrap_or(t.wind_speed_mps),
            wind_dir_deg: self.get("wind_dir_deg", at_s).unwrap_or(t.wind_dir_deg),
            ghi_w_m2: self.get("ghi_w_m2", at_s).unwrap_or(t.ghi_w_m2),
            dni_w_m2: self.get("dni_w_m2", at_s).unwrap_or(t.dni_w_m2),
            dhi_w_m2: self.get("dhi_w_m2", at_s).unwrap_or(t.dhi_w_m2),
            air_temp_c: self.get("air_temp_c", at_s).unwrap_or(t.air_temp_c),
        }
    }
    fn demand_kw(&self, _issued_s: f64, at_s: f64) -> f64 {
        self.get("demand_kw", at_s)
            .unwrap_or_else(|| self.inputs.sample(&self.inputs.demand_kw, at_s))
    }
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64 {
        self.inputs.poi_limit_min(from_s, to_s)
    }
}

/// The **oracle**: perfect weather and demand, plus the plant's own available power. It bounds
/// what open-loop planning can achieve; a planner given it is not a fair baseline.
pub struct OracleForecast<'a> {
    perfect: PerfectForecast<'a>,
    wind_kw: Vec<f64>,
    solar_kw: Option<Vec<f64>>,
}

impl<'a> OracleForecast<'a> {
    /// The oracle of `inputs`, with the plant's wind and solar availability per step of its
    /// window (`wind_kw`; `solar_kw`, `None` without solar).
    pub fn new(inputs: &'a Inputs, wind_kw: Vec<f64>, solar_kw: Option<Vec<f64>>) -> Self {
        OracleForecast {
            perfect: PerfectForecast::new(inputs),
            wind_kw,
            solar_kw,
        }
    }

    /// The oracle of `sc`'s plant on the window `inputs` and the plant's `series` derived from
    /// it, with the farm's power table (`None` without wind).
    pub fn of_plant(
        sc: &Scenario,
        power: Option<&crate::plant::turbine::PowerTable>,
        inputs: &'a Inputs,
        series: &crate::plant::PlantSeries,
    ) -> Self {
        let wind_kw = crate::plant::exogenous::wind_available_with(sc, power, inputs, series);
        let solar_kw = series.pv.as_ref().map(|p| p.available_kw.clone());
        Self::new(inputs, wind_kw, solar_kw)
    }
}

impl Forecast for OracleForecast<'_> {
    fn name(&self) -> &str {
        "oracle"
    }
    fn weather(&self, issued_s: f64, at_s: f64) -> Weather {
        self.perfect.weather(issued_s, at_s)
    }
    fn demand_kw(&self, issued_s: f64, at_s: f64) -> f64 {
        self.perfect.demand_kw(issued_s, at_s)
    }
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64 {
        self.perfect.inputs.poi_limit_min(from_s, to_s)
    }
    fn oracle_available_kw(&self, at_s: f64) -> Option<(f64, f64)> {
        let solar = self
            .solar_kw
            .as_ref()
            .map_or(0.0, |p| self.perfect.inputs.sample(p, at_s));
        Some((self.perfect.inputs.sample(&self.wind_kw, at_s), solar))
    }
}

impl ForecastSpec {
    /// Checks ranges (field names relative to the table).
    pub fn validate(&self) -> Result<()> {
        crate::limits::check_serialized(
            crate::limits::scenario_base(),
            self,
            "supervisor[].forecast",
        )
    }

    /// A short label (`noisy 15 %`).
    pub fn label(&self) -> String {
        match self {
            ForecastSpec::Perfect {} => "perfect".into(),
            ForecastSpec::Persistence { .. } => "persistence".into(),
            ForecastSpec::Noisy(p) => format!("noisy {:.0} % at 1 h", 100.0 * p.spread_1h),
            ForecastSpec::File { .. } => "file".into(),
            ForecastSpec::Oracle {} => "oracle".into(),
        }
    }
}

/// Builds a supervisor entry's forecast on each window of the run's inputs, reading what it
/// needs from files once per run (a streamed run rebuilds the forecast on every window).
#[derive(Debug)]
pub struct ForecastBuilder {
    spec: ForecastSpec,
    seed: u64,
    file: Option<std::path::PathBuf>,
    file_data: Option<std::sync::Arc<FileForecastData>>,
    power: Option<crate::plant::turbine::PowerTable>,
}

impl ForecastBuilder {
    /// The builder of `entry`'s forecast (perfect when it names none) in scenario `sc`, the
    /// plant's tables already read (the oracle models the plant's wind farm with them).
    pub fn new(sc: &Scenario, entry: &SupervisorEntry, tables: &crate::plant::PlantTables) -> Self {
        let spec = entry.forecast.clone().unwrap_or(ForecastSpec::Perfect {});
        ForecastBuilder {
            file: match &spec {
                ForecastSpec::File { path } => Some(sc.resolve(path)),
                _ => None,
            },
            power: match spec {
                ForecastSpec::Oracle {} => tables.power.clone(),
                _ => None,
            },
            spec,
            seed: sc.spec.time.seed,
            file_data: None,
        }
    }

    /// The forecast on the window `inputs` (and the plant's `series` derived from it, which
    /// only the oracle reads).
    pub fn build<'a>(
        &mut self,
        sc: &Scenario,
        inputs: &'a Inputs,
        series: &crate::plant::PlantSeries,
    ) -> Result<Box<dyn Forecast + 'a>> {
        Ok(match &self.spec {
            ForecastSpec::Perfect {} => Box::new(PerfectForecast::new(inputs)),
            ForecastSpec::Persistence { demand } => {
                Box::new(PersistenceForecast::new(inputs, *demand))
            }
            ForecastSpec::Noisy(p) => Box::new(NoisyForecast::new(inputs, *p, self.seed)),
            ForecastSpec::File { .. } => {
                let data = match &self.file_data {
                    Some(d) => d.clone(),
                    None => {
                        let path = self
                            .file
                            .as_deref()
                            .ok_or_else(|| Error::internal("a file forecast without its path"))?;
                        self.file_data
                            .insert(std::sync::Arc::new(FileForecast::read_data(inputs, path)?))
                            .clone()
                    }
                };
                Box::new(FileForecast::with_data(inputs, data))
            }
            ForecastSpec::Oracle {} => Box::new(OracleForecast::of_plant(
                sc,
                self.power.as_ref(),
                inputs,
                series,
            )),
        })
    }
}

/// The forecast `entry` of `sc` asked for (perfect by default) on `inputs`, reading its tables
/// and files (one-off uses; a run keeps a [`ForecastBuilder`]).
pub fn build<'a>(
    sc: &Scenario,
    inputs: &'a Inputs,
    entry: &SupervisorEntry,
) -> Result<Box<dyn Forecast + 'a>> {
    let (tables, series) = match entry.forecast {
        Some(ForecastSpec::Oracle {}) => {
            let tables = crate::plant::PlantTables::read(sc)?;
            let series = crate::plant::PlantSeries::build(sc, &tables, inputs)?;
            (tables, series)
        }
        _ => Default::default(),
    };
    ForecastBuilder::new(sc, entry, &tables).build(sc, inputs, &series)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(n: usize) -> Inputs {
        Inputs {
            n,
            dt_s: 60.0,
            t0_unix_s: 0.0,
            k0: 0,
            wind_speed_mps: vec![8.0; n],
            wind_dir_deg: vec![270.0; n],
            ghi_w_m2: vec![600.0; n],
            dni_w_m2: vec![700.0; n],
            dhi_w_m2: vec![100.0; n],
            air_temp_c: vec![20.0; n],
            array_wind_mps: vec![1.0; n],
            demand_kw: (0..n).map(|k| 1000.0 + k as f64).collect(),
            pressure_mbar: Vec::new(),
            poi_limit_kw: Vec::new(),
            misses: Default::default(),
        }
    }

    #[test]
    fn noisy_spread_grows_with_lead_and_matches_one_hour() {
        let x = inputs(24 * 60);
        let p = NoiseParams {
            spread_1h: 0.15,
            correlation_time_s: 3.0 * 3600.0,
            bias: 0.0,
            resolution_s: 60.0,
            seed_offset: 0,
            demand: DemandForecast::Perfect,
        };
        let f = NoisyForecast::new(&x, p, 1);
        let sd = |lead: f64| {
            let v: Vec<f64> = (0..400)
                .map(|i| f.factors(i as f64 * 60.0, i as f64 * 60.0 + lead).0.ln())
                .collect();
            (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
        };
        let (s0, s15, s60, s240) = (sd(0.0), sd(900.0), sd(3600.0), sd(4.0 * 3600.0));
        assert_eq!(s0, 0.0);
        assert!(s15 < s60 && s60 < s240, "{s15} {s60} {s240}");
        assert!((s60 - 0.15).abs() < 0.03, "{s60}");
        // Same issue time, same seed: same forecast whatever the order of the questions.
        let g = NoisyForecast::new(&x, p, 1);
        assert_eq!(g.weather(600.0, 4000.0), f.weather(600.0, 4000.0));
        assert_ne!(
            NoisyForecast::new(&x, p, 2).weather(600.0, 4000.0),
            f.weather(600.0, 4000.0)
        );
    }

    #[test]
    fn persistence_holds_the_issue_time() {
        let mut x = inputs(100);
        x.wind_speed_mps = (0..100).map(|k| k as f64 / 10.0).collect();
        let f = PersistenceForecast::new(&x, DemandForecast::Persistence);
        assert_eq!(f.weather(600.0, 3000.0).wind_speed_mps, 1.0);
        assert_eq!(f.demand_kw(600.0, 3000.0), 1010.0);
    }
}
