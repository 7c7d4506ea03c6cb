//! `hwb calibrate`: the planners' model factors fitted on a benchmark's training days only,
//! from what an operator has — the plant's measured available wind and solar power over those
//! days against what the planners' models give from the measured weather.
//!
//! - `wind_efficiency`: least squares through the origin of the measured available wind power
//!   (the farm with its wakes) on the wake-free model of the measured hub wind speed; the model
//!   is linear in the factor.
//! - `solar_derate`: least squares of the measured available PV power on the planners' PV model
//!   of the measured irradiance and temperature, by golden-section search over the derate (the
//!   model clips at the inverter's AC rating, so it is not linear in the derate).
//!
//! Each training day is run once (the benchmark's first seed, the reference supervisor: the
//! available power does not depend on the set points) and sampled every [`SAMPLE_S`] s.
//! Nothing of the test days is run or read beyond the weather file's parse.

use super::{Calibration, days_of, name_of, read_spec, sweep_text};
use crate::error::{Error, Result};
use crate::supervisor::RunContext;
use crate::supervisor::models::PlannerModels;
use crate::sweep::Sweep;
use crate::workbench::{self, InputMode, TraceSink};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Spacing of the samples of a day, s.
pub const SAMPLE_S: f64 = 60.0;

/// One sample: the time, the measured weather and the measured available (wind, solar), kW.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t_s: f64,
    weather: crate::window::Weather,
    wind_kw: f64,
    solar_kw: f64,
}

/// Fits the factors on the training days of benchmark `path` and writes them to its
/// `calibration` file (default `<stem>.calibration.toml` beside it); returns the file and the
/// calibration.
pub fn calibrate(path: &Path) -> Result<(PathBuf, Calibration)> {
    let (spec, text) = read_spec(path)?;
    let located = |e: Error| crate::scenario::locate(e, &text, path);
    let name = name_of(&spec, path, &text)?;
    let (train, _) = days_of(&spec).map_err(located)?;
    if train.is_empty() {
        return Err(located(Error::invalid("split.train", "no training day")));
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut one = spec.clone();
    one.supervisors = vec![spec.reference.clone()];
    let first = match &spec.seeds {
        crate::sweep::SeedList::List(v) => v.first().copied().unwrap_or(1),
        crate::sweep::SeedList::Range { from, .. } => *from,
    };
    one.seeds = crate::sweep::SeedList::List(vec![first]);
    let sweep = Sweep::from_text(
        &sweep_text(&name, &one, &train, &BTreeMap::new(), &dir)?,
        path,
        None,
    )?;
    let (mut samples, mut models) = (Vec::new(), Vec::new());
    for run in &sweep.runs {
        let sc = sweep.scenario_for(run)?;
        let entry = sc.supervisor(&run.supervisor)?;
        let r =
            workbench::run_entries(&sc, &[entry], &[TraceSink::Memory], false, InputMode::Auto)?
                .remove(0);
        let trace = r
            .trace
            .ok_or_else(|| Error::internal("calibration run without its trace"))?;
        let info = trace
            .info
            .clone()
            .ok_or_else(|| Error::internal("calibration trace without its run facts"))?;
        let stride = crate::num::floor_index((SAMPLE_S / info.dt_s).round().max(1.0), 1 << 30);
        let ctx = RunContext {
            plant: info.plant.clone(),
            t0_unix_s: sc.t0_unix_s,
            duration_s: info.n_steps as f64 * info.dt_s,
            dt_s: info.dt_s,
            period_s: info.period_s,
        };
        let day: Vec<Sample> = trace
            .rows
            .iter()
            .step_by(stride.max(1))
            .map(|row| Sample {
                t_s: row.t_s,
                weather: row.weather,
                wind_kw: row.plant.wind_available_kw,
                solar_kw: row.plant.solar_available_kw,
            })
            .collect();
        samples.push(day);
        models.push(ctx);
    }
    let albedo = crate::supervisor::models::default_albedo();
    // Wind: linear in the factor.
    let (mut wm, mut wp) = (0.0, 0.0);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (day, ctx) in samples.iter().zip(&models) {
        let mut m = PlannerModels::new(ctx, 1.0, albedo, 1.0);
        for s in day {
            let p = m.available_kw(s.t_s, &s.weather).0;
            if p.is_finite() {
                sxy += s.wind_kw * p;
                sxx += p * p;
                wm += s.wind_kw;
                wp += p;
            }
        }
    }
    let mut factors = BTreeMap::new();
    let mut evidence = BTreeMap::new();
    let hours = SAMPLE_S / 3600.0 / 1000.0;
    if sxx > 0.0 {
        // Within the factor's declared range (a model that under-predicts stays at 1).
        factors.insert("wind_efficiency".to_string(), (sxy / sxx).clamp(0.01, 1.0));
        evidence.insert("wind_efficiency".to_string(), [wm * hours, wp * hours]);
    }
    // Solar: golden-section search of the squared error over the derate.
    let sse = |d: f64| -> (f64, f64, f64) {
        let (mut e, mut sm, mut sp) = (0.0, 0.0, 0.0);
        for (day, ctx) in samples.iter().zip(&models) {
            let mut m = PlannerModels::new(ctx, d, albedo, 1.0);
            for s in day {
                let p = m.available_kw(s.t_s, &s.weather).1;
                e += (s.solar_kw - p).powi(2);
                sm += s.solar_kw;
                sp += p;
            }
        }
        (e, sm, sp)
    };
    let has_solar = models.iter().any(|c| c.plant.solar.is_some());
    if has_solar {
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (DERATE_RANGE.0, DERATE_RANGE.1);
        for _ in 0..60 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if sse(x1).0 <= sse(x2).0 {
                b = x2;
            } else {
                a = x1;
            }
        }
        let d = (a + b) / 2.0;
        let (_, sm, sp) = sse(1.0);
        factors.insert("solar_derate".to_string(), d);
        evidence.insert("solar_derate".to_string(), [sm * hours, sp * hours]);
    }
    let calibration = Calibration {
        benchmark: name.clone(),
        fitted_on: train,
        factors,
        evidence,
    };
    let file = dir.join(
        spec.calibration
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{name}.calibration.toml"))),
    );
    let body = toml::to_string(&calibration).map_err(|e| Error::internal(e.to_string()))?;
    let text = format!(
        "# Written by `hwb calibrate {}`: the planners' model factors fitted on the training days\n\
         # only (measured available power against the models of the measured weather, sampled\n\
         # every {SAMPLE_S} s); `evidence` holds the measured energy and the model's at a factor\n\
         # of 1, MWh.\n{body}",
        path.display()
    );
    crate::files::write_atomic(&file, text.as_bytes())?;
    Ok((file, calibration))
}

/// The search interval of the derate (within its declared range).
const DERATE_RANGE: (f64, f64) = (0.2, 1.0);
