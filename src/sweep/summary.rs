//! Sweep outputs: `runs.csv` (one row per run, deterministic metrics only, so the file does not
//! depend on the machine or the number of jobs), `summary.csv` / `summary.md` (statistics per
//! supervisor and axis value) and figures. The summary is always computed from the text of
//! `runs.csv`, so a merged set of shards gives byte-identical outputs.
//!
//! Statistics: n, mean, median, p5 and p95, quantiles interpolated linearly between order
//! statistics (Hyndman & Fan type 7, as numpy's default). Groups: every supervisor over all its
//! runs (`all`), and per value of the forecast spread and of each parameter axis; seeds are
//! replications and are not grouped.

use super::{RunResult, Sweep};
use crate::error::{Error, ErrorKind, Result};
use crate::metrics::defs;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Metric columns of `runs.csv` (the POI ones empty without an export limit).
pub fn run_metrics() -> Vec<&'static str> {
    defs::runs().map(|d| d.name).collect()
}

/// Metrics summarised.
pub fn summary_metrics() -> Vec<&'static str> {
    defs::summary().map(|d| d.name).collect()
}

/// Parameter keys of the sweep, in declaration order, deduplicated.
fn param_keys(sweep: &Sweep) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for p in &sweep.spec.axes.param {
        let k = format!("{}:{}", p.supervisor, p.key);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys
}

/// The header of `runs.csv`.
pub fn header(sweep: &Sweep) -> Vec<String> {
    let mut h: Vec<String> = [
        "id",
        "supervisor",
        "day",
        "seed",
        "demand_seed",
        "forecast_seed",
        "forecast_spread",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(param_keys(sweep).into_iter().map(|k| format!("param:{k}")));
    h.extend(run_metrics().into_iter().map(str::to_string));
    h
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The cells that describe a run (id, supervisor, seeds, spread, parameters), as `runs.csv`
/// writes them before the metrics.
pub fn run_cells(sweep: &Sweep, run: &crate::sweep::RunSpec) -> Vec<String> {
    let mut cells = vec![
        run.id.to_string(),
        run.supervisor.clone(),
        run.day.clone().unwrap_or_default(),
        run.seed.to_string(),
        opt(run.demand_seed),
        opt(run.forecast_seed),
        opt(run.forecast_spread),
    ];
    for k in &param_keys(sweep) {
        let v = run
            .params
            .iter()
            .find(|(key, _)| format!("{}:{key}", run.supervisor) == *k)
            .map(|p| p.1);
        cells.push(opt(v));
    }
    cells
}

/// The CSV lines (no header) of `results`.
pub fn rows_text(sweep: &Sweep, results: &[RunResult]) -> Vec<String> {
    results
        .iter()
        .map(|r| {
            let mut cells = run_cells(sweep, &r.run);
            for d in defs::runs() {
                let v = (d.get)(&r.metrics);
                cells.push(if v.is_finite() {
                    v.to_string()
                } else {
                    String::new()
                });
            }
            cells.join(",")
        })
        .collect()
}

/// One parsed row of `runs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run id.
    pub id: usize,
    /// The cells as written.
    pub cells: Vec<String>,
    /// The 1-based line it was read from.
    pub line: usize,
}

/// Parses `runs.csv` text; errors name the file and line.
pub fn parse_rows(text: &str, path: &Path, expected_header: &[String]) -> Result<Vec<Row>> {
    let mut lines = text.lines();
    let head = lines.next().unwrap_or_default();
    if head != expected_header.join(",") {
        return Err(Error::new(
            ErrorKind::InvalidValue,
            "runs.csv header does not match the sweep file",
        )
        .in_file(path)
        .at_line(1));
    }
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate() {
        let cells: Vec<String> = l.split(',').map(str::to_string).collect();
        if cells.len() != expected_header.len() {
            return Err(Error::new(
                ErrorKind::InvalidValue,
                format!("{} cells, expected {}", cells.len(), expected_header.len()),
            )
            .in_file(path)
            .at_line(i + 2));
        }
        let id = cells[0].parse().map_err(|_| {
            Error::new(ErrorKind::NonNumeric, format!("run id {:?}", cells[0]))
                .in_file(path)
                .at_line(i + 2)
                .with_field("id")
        })?;
        rows.push(Row {
            id,
            cells,
            line: i + 2,
        });
    }
    Ok(rows)
}

/// Statistics of one group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Runs.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 25th percentile (box plots).
    pub p25: f64,
    /// 75th percentile (box plots).
    pub p75: f64,
}

/// Type-7 quantile of sorted `v`.
fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = (v.len() - 1) as f64 * p;
    let last = v.len() - 1;
    let (lo, hi) = (
        crate::num::floor_index(h, last),
        crate::num::floor_index(h.ceil(), last),
    );
    v[lo] + (v[hi] - v[lo]) * (h - lo as f64)
}

/// Statistics of the finite values of `v`.
pub fn stats(v: &[f64]) -> Stats {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    Stats {
        n: s.len(),
        mean: if s.is_empty() {
            f64::NAN
        } else {
            s.iter().sum::<f64>() / s.len() as f64
        },
        median: quantile(&s, 0.5),
        p5: quantile(&s, 0.05),
        p95: quantile(&s, 0.95),
        p25: quantile(&s, 0.25),
        p75: quantile(&s, 0.75),
    }
}

/// A group of the summary: supervisor, axis (`all`, `forecast_spread`, `param:...`), value.
pub type GroupKey = (String, String, String);

/// Values of each summary metric per group, in first-seen order of supervisors.
pub fn groups(
    header: &[String],
    rows: &[Row],
) -> Vec<(GroupKey, BTreeMap<&'static str, Vec<f64>>)> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let axes: Vec<(String, usize)> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| *h == "forecast_spread" || h.starts_with("param:"))
        .map(|(i, h)| (h.clone(), i))
        .collect();
    let mut out: Vec<(GroupKey, BTreeMap<&'static str, Vec<f64>>)> = Vec::new();
    let mut index: BTreeMap<GroupKey, usize> = BTreeMap::new();
    for r in rows {
        let sup = r.cells[1].clone();
        let mut keys = vec![(sup.clone(), "all".to_string(), String::new())];
        for (name, i) in &axes {
            if !r.cells[*i].is_empty() {
                keys.push((sup.clone(), name.clone(), r.cells[*i].clone()));
            }
        }
        for k in keys {
            let g = *index.entry(k.clone()).or_insert_with(|| {
                out.push((k, BTreeMap::new()));
                out.len() - 1
            });
            for m in summary_metrics() {
                let v = col(m)
                    .and_then(|c| r.cells[c].parse::<f64>().ok())
                    .unwrap_or(f64::NAN);
                out[g].1.entry(m).or_default().push(v);
            }
        }
    }
    // Axis groups with a single value repeat `all`: drop them.
    let counts = out.iter().fold(
        BTreeMap::<(String, String), usize>::new(),
        |mut acc, ((s, a, _), _)| {
            *acc.entry((s.clone(), a.clone())).or_default() += 1;
            acc
        },
    );
    out.retain(|((s, a, _), _)| {
        a == "all" || counts.get(&(s.clone(), a.clone())).copied().unwrap_or(0) > 1
    });
    // Supervisors in first-seen order; within one, `all` first, then each axis by value.
    let order: Vec<String> = out
        .iter()
        .filter(|((_, a, _), _)| a == "all")
        .map(|((s, _, _), _)| s.clone())
        .collect();
    let rank = |s: &str| order.iter().position(|x| x == s).unwrap_or(usize::MAX);
    out.sort_by(|((s1, a1, v1), _), ((s2, a2, v2), _)| {
        let axis = |a: &str| (a != "all", a.to_string());
        let val = |v: &str| v.parse::<f64>().unwrap_or(f64::NAN);
        rank(s1)
            .cmp(&rank(s2))
            .then(axis(a1).cmp(&axis(a2)))
            .then(val(v1).total_cmp(&val(v2)))
    });
    out
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
    } else {
        String::new()
    }
}

/// `summary.csv` and `summary.md` text.
pub fn summary_text(sweep: &Sweep, header: &[String], rows: &[Row]) -> Result<(String, String)> {
    // The metrics summary.md shows by name: each must be one the summary collects.
    for m in [
        "rmse_kw",
        "shortfall_mwh",
        "curtailment_mwh",
        "battery_cycles",
        "pjm_score",
        "poi_excess_mwh",
    ] {
        defs::require(m, |d| d.summary, "the sweep summary")?;
    }
    let gs = groups(header, rows);
    let mut csv = String::from("supervisor,axis,value,metric,n,mean,median,p5,p95\n");
    for ((s, a, v), ms) in &gs {
        for m in summary_metrics() {
            let st = stats(ms.get(m).map_or(&[][..], |x| x.as_slice()));
            csv.push_str(&format!(
                "{s},{a},{v},{m},{},{},{},{},{}\n",
                st.n,
                num(st.mean),
                num(st.median),
                num(st.p5),
                num(st.p95)
            ));
        }
    }
    let mut md = format!(
        "# Sweep `{}`\n\nBase scenario `{}`; {} runs. Statistics over runs: mean, median, 5th and 95th percentiles (type 7).\n\n",
        sweep.name,
        sweep.spec.base.display(),
        rows.len()
    );
    // The export-limit column only when a run has a limit; a statistic of no values (no
    // reference: no tracking) is a dash.
    let poi = gs.iter().any(|(_, ms)| {
        ms.get("poi_excess_mwh")
            .is_some_and(|v| v.iter().any(|x| x.is_finite()))
    });
    md.push_str("| supervisor | axis | value | runs | RMSE kW mean | median | p5 | p95 | shortfall MWh median | p95 | curtailment MWh median | cycles median | PJM median |");
    md.push_str(if poi {
        " POI excess MWh median | max |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    } else {
        "\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    });
    let f = |v: f64, digits: usize| {
        if v.is_finite() {
            format!("{v:.digits$}")
        } else {
            "–".to_string()
        }
    };
    for ((s, a, v), ms) in &gs {
        let st = |m: &str| stats(ms.get(m).map_or(&[][..], |x| x.as_slice()));
        let (r, sh, cu, cy, pj) = (
            st("rmse_kw"),
            st("shortfall_mwh"),
            st("curtailment_mwh"),
            st("battery_cycles"),
            st("pjm_score"),
        );
        // Runs: every run of the group (curtailment is always measured).
        let runs = ms.get("curtailment_mwh").map_or(0, Vec::len);
        md.push_str(&format!(
            "| {s} | {a} | {v} | {runs} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            f(r.mean, 0),
            f(r.median, 0),
            f(r.p5, 0),
            f(r.p95, 0),
            f(sh.median, 3),
            f(sh.p95, 3),
            f(cu.median, 2),
            f(cy.median, 4),
            f(pj.median, 3)
        ));
        if poi {
            let px = st("poi_excess_mwh");
            let max = ms.get("poi_excess_mwh").map_or(f64::NAN, |v| {
                v.iter()
                    .copied()
                    .filter(|x| x.is_finite())
                    .fold(f64::NAN, f64::max)
            });
            md.push_str(&format!(" {} | {} |", f(px.median, 4), f(max, 4)));
        }
        md.push('\n');
    }
    Ok((csv, md))
}

/// Sweep facts written beside `runs.csv` (`sweep.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepMeta {
    /// Sweep name.
    pub name: String,
    /// Hash of the sweep file and base scenario.
    pub hash: String,
    /// Runs in the whole sweep.
    pub total_runs: usize,
    /// `[i, n]` for a shard.
    pub shard: Option<(usize, usize)>,
}

/// The `runs.csv` lines (no header) of shard directories of `sweep`, merged in run order: every
/// run exactly once, each row the run the sweep file makes of its id, the same sweep hash.
pub fn merge_rows(sweep: &Sweep, shard_dirs: &[PathBuf]) -> Result<Vec<String>> {
    let h = header(sweep);
    let want = format!("{:016x}", sweep.hash);
    let mut rows: Vec<(PathBuf, Row)> = Vec::new();
    for d in shard_dirs {
        let meta_path = d.join("sweep.json");
        let meta: SweepMeta = serde_json::from_str(&crate::files::read_document(&meta_path)?)
            .map_err(|e| {
                Error::new(ErrorKind::InvalidValue, format!("not a sweep.json: {e}"))
                    .in_file(&meta_path)
                    .at_line(e.line())
            })?;
        if meta.hash != want {
            return Err(Error::new(
                ErrorKind::InvalidValue,
                format!("shard of another sweep (hash {} vs {want})", meta.hash),
            )
            .in_file(&meta_path)
            .with_field("hash"));
        }
        let p = d.join("runs.csv");
        for r in parse_rows(&crate::files::read_to_string(&p)?, &p, &h)? {
            rows.push((p.clone(), r));
        }
    }
    rows.sort_by_key(|(_, r)| r.id);
    // Every run exactly once, and each row the run the sweep file says it is (a row of another
    // supervisor or seed under a run's id would be merged into the summary silently).
    let expected = &sweep.runs;
    for (i, (p, r)) in rows.iter().enumerate() {
        if r.id != i {
            let what = if r.id < i {
                format!("run {} appears twice", r.id)
            } else {
                format!("run {i} is missing (this row is run {})", r.id)
            };
            return Err(
                Error::new(ErrorKind::InvalidValue, format!("{what} in the shards"))
                    .in_file(p)
                    .at_line(r.line)
                    .with_field("id"),
            );
        }
        // The metrics as `hwb sweep` writes them: empty, or a finite number within the
        // metric's own range (none is negative; SOCs and the PJM score are at most 1).
        let metrics = run_metrics();
        let first_metric = h.len() - metrics.len();
        for (m, cell) in metrics.iter().zip(&r.cells[first_metric..]) {
            if cell.is_empty() {
                continue;
            }
            let hi = if m.starts_with("soc_") && !m.ends_with("violations") || *m == "pjm_score" {
                1.0
            } else {
                f64::MAX
            };
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() && (0.0..=hi).contains(&v) => {}
                _ => {
                    return Err(Error::new(
                        ErrorKind::OutOfRange,
                        format!("`{cell}` is not a value `hwb sweep` writes for {m}"),
                    )
                    .in_file(p)
                    .at_line(r.line)
                    .with_field(*m));
                }
            }
        }
        if let Some(run) = expected.get(i) {
            let want = run_cells(sweep, run);
            if r.cells[..want.len()] != want[..] {
                return Err(Error::new(
                    ErrorKind::InvalidValue,
                    format!(
                        "row of run {i} reads `{}`, the sweep file makes it `{}`",
                        r.cells[..want.len()].join(","),
                        want.join(",")
                    ),
                )
                .in_file(p)
                .at_line(r.line));
            }
        }
    }
    if rows.len() != sweep.total_runs {
        return Err(Error::new(
            ErrorKind::InvalidValue,
            format!(
                "the shards hold {} of {} runs",
                rows.len(),
                sweep.total_runs
            ),
        )
        .in_file(&sweep.path));
    }
    let rows: Vec<Row> = rows.into_iter().map(|(_, r)| r).collect();
    Ok(rows.into_iter().map(|r| r.cells.join(",")).collect())
}
