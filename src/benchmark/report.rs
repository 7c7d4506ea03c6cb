//! The benchmark report, computed from the text of its `runs.csv` (so shards merged give the
//! same bytes): per supervisor the mean and median of each daily metric, and against the
//! reference the paired difference with a bootstrap interval, the Wilcoxon p-value and
//! win/tie/loss counts; `benchmark.csv`, `benchmark.json`, `summary.md` and figures.

use super::Benchmark;
use crate::error::{Error, Result};
use crate::stats::{self, Interval, Wilcoxon};
use crate::sweep::summary::Row;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Metrics reported, and whether lower is better: the benchmark's metrics of
/// [`crate::metrics::defs::METRICS`] (fewer mode switches are better: each costs the battery a
/// ramp through zero; supervisors without modes report 0).
pub fn metrics() -> Vec<(&'static str, bool)> {
    crate::metrics::defs::benchmark()
        .map(|d| (d.name, d.better == crate::metrics::defs::Better::Lower))
        .collect()
}

/// One supervisor's result on one metric.
#[derive(Debug, Clone, Serialize)]
pub struct MetricResult {
    /// Mean over test days of the daily value (a day's value: the mean over its seeds).
    pub mean: f64,
    /// Median over test days.
    pub median: f64,
    /// Against the reference: the mean paired difference (this minus the reference) and its
    /// bootstrap interval (`None` for the reference itself).
    pub paired: Option<Interval>,
    /// The Wilcoxon signed-rank test of the per-day differences.
    pub wilcoxon: Option<Wilcoxon>,
    /// Days this supervisor did better, the same, worse than the reference.
    pub wins_ties_losses: Option<[usize; 3]>,
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Benchmark name.
    pub benchmark: String,
    /// The reference supervisor.
    pub reference: String,
    /// Test days.
    pub test_days: Vec<String>,
    /// Training days (what the factors were fitted on).
    pub train_days: Vec<String>,
    /// Seeds per day.
    pub seeds_per_day: usize,
    /// Where the model factors came from.
    pub factors_from: String,
    /// The factors applied.
    pub factors: BTreeMap<String, f64>,
    /// Resamples and level of the intervals.
    pub bootstrap: (usize, f64),
    /// Per supervisor (in the benchmark's order), per metric.
    pub results: Vec<(String, BTreeMap<String, MetricResult>)>,
    /// Per supervisor, the daily RMSE (mean over seeds) in test-day order, kW.
    pub daily_rmse_kw: Vec<(String, Vec<f64>)>,
}

/// Seed of the bootstrap (fixed: the report is a function of `runs.csv` alone).
const BOOTSTRAP_SEED: u64 = 0x00b0_0757;

/// Builds the report from parsed `runs.csv` rows with header `header`.
pub fn build(bench: &Benchmark, header: &[String], rows: &[Row]) -> Result<Report> {
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| Error::internal(format!("runs.csv has no column {name}")))
    };
    let (c_sup, c_day, c_seed) = (col("supervisor")?, col("day")?, col("seed")?);
    // value[supervisor][metric][day] = (seed, value) pairs.
    type ByDay = BTreeMap<String, Vec<(String, f64)>>;
    let mut values: BTreeMap<String, BTreeMap<&str, ByDay>> = BTreeMap::new();
    for r in rows {
        for (m, _) in metrics() {
            let v: f64 = r.cells[col(m)?].parse().unwrap_or(f64::NAN);
            values
                .entry(r.cells[c_sup].clone())
                .or_default()
                .entry(m)
                .or_default()
                .entry(r.cells[c_day].clone())
                .or_default()
                .push((r.cells[c_seed].clone(), v));
        }
    }
    let sups: Vec<String> = bench.sweep.spec.supervisors.clone();
    let sups = if sups.is_empty() {
        bench
            .sweep
            .base
            .spec
            .supervisor
            .iter()
            .map(|e| e.name.clone())
            .collect()
    } else {
        sups
    };
    let days = &bench.test;
    let reference = &bench.spec.reference;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let daily = |s: &str, m: &str| -> Vec<f64> {
        days.iter()
            .map(|d| {
                let v: Vec<f64> = values
                    .get(s)
                    .and_then(|x| x.get(m))
                    .and_then(|x| x.get(d))
                    .map(|x| x.iter().map(|p| p.1).collect())
                    .unwrap_or_default();
                if v.is_empty() { f64::NAN } else { mean(&v) }
            })
            .collect()
    };
    let mut results = Vec::new();
    let mut daily_rmse = Vec::new();
    for s in &sups {
        let mut per = BTreeMap::new();
        for (m, lower_better) in metrics() {
            let d = daily(s, m);
            let finite: Vec<f64> = d.iter().copied().filter(|x| x.is_finite()).collect();
            let mut sorted = finite.clone();
            sorted.sort_by(f64::total_cmp);
            let (paired, wilcoxon, wtl) = if s == reference {
                (None, None, None)
            } else {
                // Pairs by day and seed.
                let by_day: Vec<Vec<f64>> = days
                    .iter()
                    .map(|day| {
                        let mine = values
                            .get(s)
                            .and_then(|x| x.get(m))
                            .and_then(|x| x.get(day));
                        let theirs = values
                            .get(reference)
                            .and_then(|x| x.get(m))
                            .and_then(|x| x.get(day));
                        match (mine, theirs) {
                            (Some(a), Some(b)) => a
                                .iter()
                                .filter_map(|(seed, v)| {
                                    b.iter().find(|(s2, _)| s2 == seed).map(|(_, w)| v - w)
                                })
                                .filter(|x| x.is_finite())
                                .collect(),
                            _ => Vec::new(),
                        }
                    })
                    .collect();
                let ci = stats::bootstrap_ci(
                    &by_day,
                    bench.spec.bootstrap_resamples,
                    bench.spec.confidence,
                    BOOTSTRAP_SEED,
                );
                let day_means: Vec<f64> = by_day
                    .iter()
                    .filter(|v| !v.is_empty())
                    .map(|v| mean(v))
                    .collect();
                let w = stats::wilcoxon(&day_means);
                let mut wtl = [0usize; 3];
                for x in &day_means {
                    let better = if lower_better { *x < 0.0 } else { *x > 0.0 };
                    let idx = if *x == 0.0 {
                        1
                    } else if better {
                        0
                    } else {
                        2
                    };
                    wtl[idx] += 1;
                }
                (Some(ci), Some(w), Some(wtl))
            };
            per.insert(
                m.to_string(),
                MetricResult {
                    mean: mean(&finite),
                    median: stats::quantile_sorted(&sorted, 0.5),
                    paired,
                    wilcoxon,
                    wins_ties_losses: wtl,
                },
            );
        }
        let rmse = crate::metrics::defs::require("rmse_kw", |d| d.benchmark, "the daily RMSE")?;
        daily_rmse.push((s.clone(), daily(s, rmse)));
        results.push((s.clone(), per));
    }
    let (factors_from, factors) = match &bench.calibration {
        Some((p, c)) => (
            format!(
                "`hwb calibrate` on the {} training days ({})",
                c.fitted_on.len(),
                p.file_name()
                    .map_or(String::new(), |f| f.to_string_lossy().into_owned())
            ),
            c.factors.clone(),
        ),
        None => (
            "the base scenario's own values (no calibration)".into(),
            BTreeMap::new(),
        ),
    };
    let seeds_per_day = match &bench.spec.seeds {
        crate::sweep::SeedList::List(v) => v.len(),
        crate::sweep::SeedList::Range { from, to } => usize::try_from(to.saturating_sub(*from))
            .unwrap_or(usize::MAX)
            .saturating_add(1),
    };
    Ok(Report {
        benchmark: bench.name.clone(),
        reference: reference.clone(),
        test_days: days.clone(),
        train_days: bench.train.clone(),
        seeds_per_day,
        factors_from,
        factors,
        bootstrap: (bench.spec.bootstrap_resamples, bench.spec.confidence),
        results,
        daily_rmse_kw: daily_rmse,
    })
}

/// Writes `benchmark.csv`, `benchmark.json` and `summary.md` (linking `figs`) into `dir`.
pub fn write(dir: &Path, r: &Report, figs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.4}")
        } else {
            String::new()
        }
    };
    let mut csv = String::from(
        "supervisor,metric,mean,median,diff_mean,diff_lo,diff_hi,wilcoxon_p,wins,ties,losses\n",
    );
    let mut md = format!(
        "# Benchmark `{}`\n\n- **Split**: {} test days ({} … {}), {} seeds per day; model factors from {}{}.\n\
         - **Training days** ({}): {}.\n- **Reference**: `{}`. Paired differences are this supervisor minus \
         the reference, per day (the mean over its seeds), with a {:.0} % percentile bootstrap interval over \
         days ({} resamples, seeds resampled within days) and the two-sided Wilcoxon signed-rank p-value of \
         the per-day differences. Wins/ties/losses count days (lower is better except PJM).\n\n",
        r.benchmark,
        r.test_days.len(),
        r.test_days.first().map_or("", String::as_str),
        r.test_days.last().map_or("", String::as_str),
        r.seeds_per_day,
        r.factors_from,
        if r.factors.is_empty() {
            String::new()
        } else {
            format!(
                " ({})",
                r.factors
                    .iter()
                    .map(|(k, v)| format!("{k} = {v:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
        r.train_days.len(),
        if r.train_days.is_empty() {
            "none (no model factor is fitted)".to_string()
        } else {
            r.train_days.join(", ")
        },
        r.reference,
        r.bootstrap.1 * 100.0,
        r.bootstrap.0,
    );
    for (m, _) in metrics() {
        md.push_str(&format!(
            "## {m}\n\n| supervisor | mean | median | − reference (mean) | {:.0} % CI | Wilcoxon p | W/T/L |\n|---|---|---|---|---|---|---|\n",
            r.bootstrap.1 * 100.0
        ));
        for (s, per) in &r.results {
            let x = &per[m];
            let (d, lo, hi) = x
                .paired
                .map_or((f64::NAN, f64::NAN, f64::NAN), |c| (c.estimate, c.lo, c.hi));
            let p = x.wilcoxon.map_or(f64::NAN, |w| w.p_value);
            let wtl = x.wins_ties_losses.map_or(String::from("—"), |w| {
                format!("{}/{}/{}", w[0], w[1], w[2])
            });
            md.push_str(&format!(
                "| {s} | {} | {} | {} | {} | {} | {wtl} |\n",
                f(x.mean),
                f(x.median),
                if x.paired.is_some() {
                    f(d)
                } else {
                    "(reference)".into()
                },
                if x.paired.is_some() {
                    format!("[{}, {}]", f(lo), f(hi))
                } else {
                    "—".into()
                },
                if x.paired.is_some() {
                    f(p)
                } else {
                    "—".into()
                },
            ));
            let w = x.wins_ties_losses.unwrap_or_default();
            csv.push_str(&format!(
                "{s},{m},{},{},{},{},{},{},{},{},{}\n",
                f(x.mean),
                f(x.median),
                f(d),
                f(lo),
                f(hi),
                f(p),
                w[0],
                w[1],
                w[2]
            ));
        }
        md.push('\n');
    }
    let json = serde_json::to_string_pretty(r).map_err(|e| Error::internal(e.to_string()))?;
    if !figs.is_empty() {
        md.push_str("## Figures\n");
        for p in figs {
            let rel = p.strip_prefix(dir).unwrap_or(p).display().to_string();
            md.push_str(&format!("\n![{rel}]({rel})\n"));
        }
    }
    crate::files::write_atomic(&dir.join("benchmark.csv"), csv.as_bytes())?;
    crate::files::write_atomic(&dir.join("benchmark.json"), (json + "\n").as_bytes())?;
    crate::files::write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    let mut out = vec![
        dir.join("benchmark.csv"),
        dir.join("benchmark.json"),
        dir.join("summary.md"),
    ];
    out.extend(figs.iter().cloned());
    Ok(out)
}
