//! Running supervisors on a scenario and writing what comes out: traces, metrics, summaries.

use crate::error::{Error, ErrorKind, Result};
use crate::files;
use crate::forecast::PerfectForecast;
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
}

/// Runs one supervisor entry of `sc` on `inputs`.
pub fn run_entry(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    sink: &TraceSink,
) -> Result<RunResult> {
    let mut sup = supervisor::build(entry, sc)?;
    let forecast = PerfectForecast::new(inputs);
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
        sim::run(sc, inputs, entry, sup.as_mut(), &forecast, &mut obs)?
    };
    Ok(RunResult {
        supervisor: entry.name.clone(),
        metrics: acc.finish(),
        outcome,
        trace: keep.then_some(buf),
    })
}

/// Runs the named supervisors (all when `names` is empty) on the same inputs.
pub fn run_many(
    sc: &Scenario,
    names: &[String],
    trace_dir: Option<&Path>,
    keep_traces: bool,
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
        out.push(run_entry(sc, &inputs, e, &sink)?);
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

/// A Markdown summary of a comparison.
pub fn summary_markdown(sc: &Scenario, results: &[RunResult], command: &str) -> String {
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
    md.push_str("\n## Metrics\n\n| supervisor | RMSE kW | RMSE % | MAE kW | max |e| kW | within ±2 % | shortfall MWh | surplus MWh | curtailment MWh | cycles | SOC range | fallbacks | median µs | p99 µs |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in results {
        let m = &r.metrics;
        md.push_str(&format!(
            "| {} | {:.1} | {:.2} | {:.1} | {:.1} | {:.1} % | {:.3} | {:.3} | {:.3} | {:.4} | {:.4}–{:.4} | {} | {:.2} | {:.2} |\n",
            r.supervisor,
            m.rmse_kw,
            m.rmse_pct,
            m.mae_kw,
            m.max_abs_error_kw,
            100.0 * m.within_2pct_share,
            m.shortfall_mwh,
            m.surplus_mwh,
            m.curtailment_mwh,
            m.battery_cycles,
            m.soc_min,
            m.soc_max,
            m.fallbacks,
            m.compute_median_us,
            m.compute_p99_us
        ));
    }
    md.push_str(&format!(
        "\nProduced by `{command}` (workbench {}).\n",
        crate::VERSION
    ));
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
    let dt = inputs.dt_s;
    let ctx = crate::supervisor::RunContext {
        plant: plant.info().clone(),
        t0_unix_s: inputs.t0_unix_s,
        duration_s: inputs.n as f64 * dt,
        dt_s: dt,
        period_s: sc.period_steps(entry).max(1) as f64 * dt,
    };
    let forecast = PerfectForecast::new(&inputs);
    let mut sup = supervisor::build(entry, sc)?;
    sup.reset(&ctx, &forecast)?;
    if let Some(s) = state {
        sup.load_state_json(s)?;
    }
    let d = sup.step(obs, &forecast)?;
    Ok(DecideOutput {
        decision: d,
        components: d.set_points.components(),
        state: sup.state_json(),
    })
}
