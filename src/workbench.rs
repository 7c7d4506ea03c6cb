//! Running supervisors on a scenario and writing what comes out: traces, metrics, summaries.

use crate::error::{Error, ErrorKind, Result};
use crate::files;
use crate::forecast::{Forecast, PerfectForecast};
use crate::metrics::{self, Metrics, MetricsAccumulator};
use crate::scenario::{Inputs, Scenario, SupervisorEntry, build_inputs};
use crate::sim::{self, CsvTraceWriter, Observer, RunOutcome, TraceBuffer};
use crate::supervisor;
use std::path::{Path, PathBuf};

/// Where a run's trace goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TraceSink {
    /// Not recorded.
    None,
    /// Kept in memory (and returned).
    Memory,
    /// Streamed to this CSV file.
    File(PathBuf),
    /// Kept in memory and streamed to this CSV file.
    Both(PathBuf),
}

/// One supervisor's run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Supervisor name.
    pub supervisor: String,
    /// Its metrics.
    pub metrics: Metrics,
    /// Loop timing.
    pub outcome: RunOutcome,
    /// The trace, when kept in memory.
    pub trace: Option<TraceBuffer>,
    /// The figure columns, when recorded.
    pub series: Option<crate::report::Series>,
}

/// The forecast an entry asked for (perfect by default).
pub fn build_forecast<'a>(
    sc: &Scenario,
    inputs: &'a Inputs,
    entry: &SupervisorEntry,
) -> Result<Box<dyn Forecast + 'a>> {
    use crate::forecast::{
        FileForecast, ForecastSpec, NoisyForecast, OracleForecast, PersistenceForecast,
    };
    Ok(match &entry.forecast {
        None | Some(ForecastSpec::Perfect {}) => Box::new(PerfectForecast::new(inputs)),
        Some(ForecastSpec::Persistence { demand }) => {
            Box::new(PersistenceForecast::new(inputs, *demand))
        }
        Some(ForecastSpec::Noisy(p)) => Box::new(NoisyForecast::new(inputs, *p, sc.spec.time.seed)),
        Some(ForecastSpec::File { path }) => {
            Box::new(FileForecast::read(inputs, &sc.resolve(path))?)
        }
        Some(ForecastSpec::Oracle {}) => Box::new(OracleForecast::new(
            inputs,
            crate::plant::exogenous::wind_available_series(sc, inputs)?,
        )),
    })
}

/// Runs one supervisor entry of `sc` on `inputs`.
pub fn run_entry(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    sink: &TraceSink,
) -> Result<RunResult> {
    run_entry_with_series(sc, inputs, entry, sink, false)
}

/// [`run_entry`], also recording the columns the report's figures draw when `series`.
pub fn run_entry_with_series(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    sink: &TraceSink,
    series: bool,
) -> Result<RunResult> {
    let mut rec = series.then(|| crate::report::SeriesRecorder::new(&entry.name));
    let mut sup = supervisor::build(entry, sc)?;
    let forecast = build_forecast(sc, inputs, entry)?;
    let mut acc = MetricsAccumulator::new();
    let per_turbine = sc.spec.output.per_turbine;
    let mut buf = TraceBuffer::new(per_turbine);
    let mut writer = match sink {
        TraceSink::File(p) | TraceSink::Both(p) => Some(CsvTraceWriter::new(p, per_turbine)),
        _ => None,
    };
    let keep = matches!(sink, TraceSink::Memory | TraceSink::Both(_));
    let outcome = {
        let mut obs: Vec<&mut dyn Observer> = vec![&mut acc];
        if keep {
            obs.push(&mut buf);
        }
        if let Some(w) = writer.as_mut() {
            obs.push(w);
        }
        if let Some(r) = rec.as_mut() {
            obs.push(r);
        }
        sim::run(sc, inputs, entry, sup.as_mut(), forecast.as_ref(), &mut obs)?
    };
    Ok(RunResult {
        supervisor: entry.name.clone(),
        metrics: acc.finish(),
        outcome,
        trace: keep.then_some(buf),
        series: rec.map(|r| r.series),
    })
}

/// Runs the named supervisors (all when `names` is empty) on the same inputs.
pub fn run_many(
    sc: &Scenario,
    names: &[String],
    trace_dir: Option<&Path>,
    keep_traces: bool,
    series: bool,
) -> Result<(Inputs, Vec<RunResult>)> {
    let inputs = build_inputs(sc)?;
    let entries: Vec<&SupervisorEntry> = if names.is_empty() {
        sc.spec.supervisor.iter().collect()
    } else {
        names
            .iter()
            .map(|n| sc.supervisor(n))
            .collect::<Result<_>>()?
    };
    if entries.is_empty() {
        return Err(Error::new(
            ErrorKind::MissingKey,
            "the scenario lists no [[supervisor]]",
        )
        .in_file(&sc.path)
        .with_field("supervisor"));
    }
    let mut out = Vec::new();
    for e in entries {
        let sink = match (trace_dir, keep_traces) {
            (Some(d), true) => TraceSink::Both(d.join(format!("{}.csv", e.name))),
            (Some(d), false) => TraceSink::File(d.join(format!("{}.csv", e.name))),
            (None, true) => TraceSink::Memory,
            (None, false) => TraceSink::None,
        };
        out.push(run_entry_with_series(sc, &inputs, e, &sink, series)?);
    }
    Ok((inputs, out))
}

/// Writes `metrics.json` and `metrics.csv` for `results` into `dir`, atomically.
pub fn write_metrics(dir: &Path, sc: &Scenario, results: &[RunResult]) -> Result<()> {
    let rows: Vec<(String, Metrics)> = results
        .iter()
        .map(|r| (r.supervisor.clone(), r.metrics.clone()))
        .collect();
    let mut obj = serde_json::Map::new();
    obj.insert("scenario".into(), sc.name.clone().into());
    obj.insert("workbench_version".into(), crate::VERSION.into());
    let mut sups = serde_json::Map::new();
    for (n, m) in &rows {
        sups.insert(
            n.clone(),
            serde_json::to_value(m).map_err(|e| Error::internal(e.to_string()))?,
        );
    }
    obj.insert("supervisors".into(), sups.into());
    let json = serde_json::to_string_pretty(&obj).map_err(|e| Error::internal(e.to_string()))?;
    files::write_atomic(&dir.join("metrics.json"), json.as_bytes())?;
    files::write_atomic(&dir.join("metrics.csv"), metrics::to_csv(&rows).as_bytes())
}

/// A Markdown summary of a comparison: scenario, metrics, figures (when drawn), command.
pub fn summary_markdown(
    sc: &Scenario,
    results: &[RunResult],
    figures: &[crate::report::Figure],
    command: &str,
) -> String {
    let rows: Vec<(String, Metrics)> = results
        .iter()
        .map(|r| (r.supervisor.clone(), r.metrics.clone()))
        .collect();
    format!(
        "{}{}",
        summary_header(sc),
        crate::report::summary_body(&rows, figures, command)
    )
}

/// The figures' facts of `sc`.
pub fn figure_meta(sc: &Scenario) -> crate::report::FigureMeta {
    let s = &sc.spec;
    crate::report::FigureMeta {
        scenario: sc.name.clone(),
        start_utc: s.time.start_utc.clone(),
        duration_s: s.time.duration_s,
        soc_limits: s.battery.as_ref().map(|b| (b.soc_min, b.soc_max)),
        has_wind: s.wind.is_some(),
        has_solar: s.solar.is_some(),
    }
}

/// The summary's scenario section.
pub fn summary_header(sc: &Scenario) -> String {
    let s = &sc.spec;
    let mut md = format!("# {}\n\n{}\n\n", sc.name, s.description);
    md.push_str(&format!(
        "- start {}, {} s simulated at dt = {} s, supervisory period {} s\n",
        s.time.start_utc, s.time.duration_s, s.time.dt_s, s.time.supervisory_period_s
    ));
    if let Some(w) = &s.wind {
        md.push_str(&format!(
            "- wind: {} turbines, rating {} kW\n",
            w.n_turbines,
            w.rating_kw.map_or("table".into(), |r| r.to_string())
        ));
    }
    if let Some(p) = &s.solar {
        md.push_str(&format!(
            "- solar: {} kW DC, DC/AC {}, {:?} at {:.4}, {:.4}\n",
            p.capacity_dc_kw, p.dc_ac_ratio, p.array_type, p.latitude_deg, p.longitude_deg
        ));
    }
    if let Some(b) = &s.battery {
        md.push_str(&format!(
            "- battery: {} / {} kW, {} kWh, SOC {} in [{}, {}], round trip {}\n",
            b.charge_rate_kw,
            b.discharge_rate_kw,
            b.energy_kwh,
            b.soc_initial,
            b.soc_min,
            b.soc_max,
            b.roundtrip_efficiency
        ));
    }
    md
}

/// What `hwb decide` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DecideOutput {
    /// The decision.
    pub decision: crate::supervisor::Decision,
    /// The per-component set points that follow from it.
    pub components: crate::plant::ComponentSetPoints,
    /// The supervisor's state after the step (feed back with `--state`).
    pub state: Option<serde_json::Value>,
}

/// One supervisory step of supervisor `name` of `sc` from an observation and optional state.
pub fn decide(
    sc: &Scenario,
    name: &str,
    obs: &crate::supervisor::Observation,
    state: Option<&serde_json::Value>,
) -> Result<DecideOutput> {
    let entry = sc.supervisor(name)?;
    let inputs = build_inputs(sc)?;
    let plant = crate::plant::Plant::new(sc, &inputs)?;
    let ctx = sim::context(sc, &inputs, entry, plant.info());
    let forecast = build_forecast(sc, &inputs, entry)?;
    let mut sup = supervisor::build(entry, sc)?;
    sup.reset(&ctx, forecast.as_ref())?;
    if let Some(s) = state {
        sup.load_state_json(s)?;
    }
    let d = sup.step(obs, forecast.as_ref())?;
    Ok(DecideOutput {
        decision: d,
        components: d.set_points.components(),
        state: sup.state_json(),
    })
}

/// One row of a forecast study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudyRow {
    /// Supervisor (scenario entry).
    pub supervisor: String,
    /// Forecast rung (`oracle`, `perfect`, `noisy 15 % at 1 h`, or `none` for supervisors
    /// that use no forecast).
    pub forecast: String,
    /// Seeds run for this rung.
    pub seeds: usize,
    /// Median over seeds of the RMSE, kW.
    pub rmse_kw: f64,
    /// Largest RMSE over seeds, kW.
    pub rmse_max_kw: f64,
    /// Median shortfall, MWh.
    pub shortfall_mwh: f64,
    /// Median curtailment, MWh.
    pub curtailment_mwh: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Runs every supervisor of `sc` down the forecast rungs: planners (dispatch entries) with the
/// oracle, perfect weather through their own models, and noisy forecasts of each spread at one
/// hour (seeds `1..=seeds`, the forecast's seed offset); supervisors without forecasts once.
pub fn forecast_study(sc: &Scenario, spreads: &[f64], seeds: usize) -> Result<Vec<StudyRow>> {
    use crate::forecast::{DemandForecast, ForecastSpec, NoiseParams};
    let inputs = build_inputs(sc)?;
    let mut rows = Vec::new();
    let summarize = |name: &str, label: String, ms: &[Metrics]| StudyRow {
        supervisor: name.to_string(),
        forecast: label,
        seeds: ms.len(),
        rmse_kw: median(ms.iter().map(|m| m.rmse_kw).collect()),
        rmse_max_kw: ms
            .iter()
            .map(|m| m.rmse_kw)
            .fold(f64::NEG_INFINITY, f64::max),
        shortfall_mwh: median(ms.iter().map(|m| m.shortfall_mwh).collect()),
        curtailment_mwh: median(ms.iter().map(|m| m.curtailment_mwh).collect()),
    };
    for e in &sc.spec.supervisor {
        if e.dispatch.is_none() {
            let r = run_entry(sc, &inputs, e, &TraceSink::None)?;
            rows.push(summarize(&e.name, "none".into(), &[r.metrics]));
            continue;
        }
        let mut rungs: Vec<(String, Vec<ForecastSpec>)> = vec![
            ("oracle".into(), vec![ForecastSpec::Oracle {}]),
            ("perfect".into(), vec![ForecastSpec::Perfect {}]),
        ];
        for &s in spreads {
            let specs = (1..=seeds.max(1) as u64)
                .map(|k| {
                    ForecastSpec::Noisy(NoiseParams {
                        spread_1h: s,
                        correlation_time_s: 3.0 * 3600.0,
                        bias: 0.0,
                        resolution_s: 60.0,
                        seed_offset: k,
                        demand: DemandForecast::Perfect,
                    })
                })
                .collect();
            rungs.push((format!("noisy {:.0} % at 1 h", 100.0 * s), specs));
        }
        for (label, specs) in rungs {
            let mut ms = Vec::new();
            for f in specs {
                let mut entry = e.clone();
                entry.forecast = Some(f);
                ms.push(run_entry(sc, &inputs, &entry, &TraceSink::None)?.metrics);
            }
            rows.push(summarize(&e.name, label, &ms));
        }
    }
    Ok(rows)
}

/// The study as a Markdown table.
pub fn study_markdown(rows: &[StudyRow]) -> String {
    let mut s = String::from(
        "| supervisor | forecast | seeds | RMSE kW (median) | RMSE kW (max) | shortfall MWh | curtailment MWh |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {:.0} | {:.0} | {:.3} | {:.3} |\n",
            r.supervisor,
            r.forecast,
            r.seeds,
            r.rmse_kw,
            r.rmse_max_kw,
            r.shortfall_mwh,
            r.curtailment_mwh
        ));
    }
    s
}
