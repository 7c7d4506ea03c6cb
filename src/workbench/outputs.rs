//! What a run writes besides its traces: metrics files, the summary and the figures' labels.

use super::RunResult;
use crate::error::{Error, Result};
use crate::files;
use crate::metrics::{self, Metrics};
use crate::scenario::Scenario;
use std::path::Path;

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
        warmup_s: sc.spec.time.warmup_s,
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
