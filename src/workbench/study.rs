//! Forecast studies: each planner's metrics over forecast spreads and seeds.

use super::*;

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
    /// Largest export above the interconnect limit over seeds, MWh (`None` without a limit).
    pub poi_excess_max_mwh: Option<f64>,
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
    // The study holds the whole run's inputs and runs each planner down every rung: budget it
    // before anything is built.
    let mut est = crate::budget::Estimate::default();
    for e in &sc.spec.supervisor {
        let rungs = if crate::supervisor::registry::reads_forecasts(e) {
            2.0 + spreads.len() as f64 * seeds.max(1) as f64
        } else {
            1.0
        };
        let one = crate::budget::estimate_run(sc, &[e], crate::budget::Outputs::default());
        est = est.then(one.times(rungs, &format!("forecast rungs of `{}`", e.name)));
    }
    est = est.then(crate::budget::whole_inputs(sc));
    est.runs_keys = "--seeds, --spreads (seeds × spreads runs per dispatch entry)".into();
    est.runs_hint = "use fewer --seeds or --spreads".into();
    crate::budget::check(&est, crate::budget::Caps::of(sc), &sc.path)
        .map_err(|e| crate::scenario::locate(e, &sc.text, &sc.path))?;
    let inputs = build_inputs(sc)?;
    let plant_series = PlantSeries::build(sc, &PlantTables::read(sc)?, &inputs)?;
    let mut rows = Vec::new();
    let summarize = |name: &str, label: String, ms: &[Metrics]| StudyRow {
        supervisor: name.to_string(),
        forecast: label,
        seeds: ms.len(),
        rmse_kw: median(ms.iter().map(|m| m.rmse_kw).collect()),
        // NaN (no reference) when no seed has a tracking error.
        rmse_max_kw: ms.iter().map(|m| m.rmse_kw).fold(f64::NAN, f64::max),
        shortfall_mwh: median(ms.iter().map(|m| m.shortfall_mwh).collect()),
        curtailment_mwh: median(ms.iter().map(|m| m.curtailment_mwh).collect()),
        poi_excess_max_mwh: ms.iter().filter_map(|m| m.poi_excess_mwh).reduce(f64::max),
    };
    for e in &sc.spec.supervisor {
        if !crate::supervisor::registry::reads_forecasts(e) {
            let r = run_entry_on(sc, &inputs, &plant_series, e, &TraceSink::None)?;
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
                ms.push(
                    run_entry_on(sc, &inputs, &plant_series, &entry, &TraceSink::None)?.metrics,
                );
            }
            rows.push(summarize(&e.name, label, &ms));
        }
    }
    Ok(rows)
}

/// A number for the study's tables: empty (CSV) or a dash (Markdown) when not finite.
fn cell(v: f64, digits: Option<usize>) -> String {
    match (v.is_finite(), digits) {
        (true, Some(d)) => format!("{v:.d$}"),
        (true, None) => v.to_string(),
        (false, Some(_)) => "–".to_string(),
        (false, None) => String::new(),
    }
}

/// The study as CSV (`forecast_study.csv`; the POI column empty without a limit).
pub fn study_csv(rows: &[StudyRow]) -> String {
    let mut csv = String::from(
        "supervisor,forecast,seeds,rmse_kw,rmse_max_kw,shortfall_mwh,curtailment_mwh,poi_excess_max_mwh\n",
    );
    for r in rows {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            r.supervisor,
            r.forecast,
            r.seeds,
            cell(r.rmse_kw, None),
            cell(r.rmse_max_kw, None),
            cell(r.shortfall_mwh, None),
            cell(r.curtailment_mwh, None),
            cell(r.poi_excess_max_mwh.unwrap_or(f64::NAN), None),
        ));
    }
    csv
}

/// The study as a Markdown table (with the largest export above the interconnect limit when
/// the plant has one).
pub fn study_markdown(rows: &[StudyRow]) -> String {
    let poi = rows.iter().any(|r| r.poi_excess_max_mwh.is_some());
    let mut s = String::from(
        "| supervisor | forecast | seeds | RMSE kW (median) | RMSE kW (max) | shortfall MWh | curtailment MWh |",
    );
    s.push_str(if poi {
        " POI excess MWh (max) |\n|---|---|---|---|---|---|---|---|\n"
    } else {
        "\n|---|---|---|---|---|---|---|\n"
    });
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.supervisor,
            r.forecast,
            r.seeds,
            cell(r.rmse_kw, Some(0)),
            cell(r.rmse_max_kw, Some(0)),
            cell(r.shortfall_mwh, Some(3)),
            cell(r.curtailment_mwh, Some(3)),
        ));
        if poi {
            s.push_str(&format!(
                " {} |",
                cell(r.poi_excess_max_mwh.unwrap_or(f64::NAN), Some(4))
            ));
        }
        s.push('\n');
    }
    s
}
