//! Comparison reports: the figures (PNG, drawn offline with plotters and embedded fonts), the
//! Markdown summary, and `report.json`, which lets `hwb plot` redraw everything from the saved
//! traces without re-running.

pub mod draw;
pub mod figures;
pub mod series;

use crate::error::{Error, ErrorKind, Result};
use crate::metrics::Metrics;
pub use figures::FigureMeta;
pub use series::{Series, SeriesRecorder};
use std::path::{Path, PathBuf};

/// One rendered figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Figure {
    /// Caption for the summary.
    pub caption: String,
    /// Path relative to the report directory.
    pub file: String,
}

/// A supervisor's trace in a report directory: `traces/<name>.csv`, or `.parquet` when only
/// that exists.
fn trace_file(dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    let csv = dir.join("traces").join(format!("{name}.csv"));
    let parquet = csv.with_extension("parquet");
    if !csv.is_file() && parquet.is_file() {
        parquet
    } else {
        csv
    }
}

/// What `report.json` holds: enough to redraw the report from `traces/` and `metrics.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReportMeta {
    /// Figure facts of the scenario.
    pub figure: FigureMeta,
    /// The summary's scenario section (Markdown).
    pub header_md: String,
    /// Supervisors in scenario order (their colours follow this order).
    pub supervisors: Vec<String>,
    /// The command that produced the report.
    pub command: String,
}

/// A file-name-safe form of a supervisor name.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

type Job<'a> = Box<dyn FnOnce() -> Result<PathBuf> + Send + 'a>;

/// Draws every figure of the report into `dir/figures/`: the per-supervisor set (outputs,
/// solar, wind, battery — those the plant has) and the five comparisons. Series must be in
/// scenario order; `metrics` names the same supervisors. Figures are drawn on up to two threads.
pub fn render(
    dir: &Path,
    meta: &FigureMeta,
    series: &[Series],
    metrics: &[(String, Metrics)],
) -> Result<Vec<Figure>> {
    let (figs, held) = render_held(dir, meta, series, metrics)?;
    draw::commit_held(held)?;
    Ok(figs)
}

/// [`render`], with the figures drawn but not yet moved into place: the caller moves them
/// ([`draw::commit_held`]) once the disk is quiet, or drops them (removing them).
pub fn render_held(
    dir: &Path,
    meta: &FigureMeta,
    series: &[Series],
    metrics: &[(String, Metrics)],
) -> Result<(Vec<Figure>, Vec<draw::PngFile>)> {
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| Error::io(&fig_dir, &e))?;
    let colours: Vec<_> = (0..series.len()).map(draw::supervisor_colour).collect();
    let coloured: Vec<figures::Coloured> =
        series.iter().zip(&colours).map(|(s, c)| (s, *c)).collect();
    let rows: Vec<(String, &Metrics, plotters::style::RGBColor)> = series
        .iter()
        .zip(colours.iter())
        .map(|(s, c)| {
            let m = metrics
                .iter()
                .find(|(n, _)| *n == s.supervisor)
                .map(|(_, m)| m);
            m.map(|m| (s.supervisor.clone(), m, *c)).ok_or_else(|| {
                Error::new(
                    ErrorKind::MissingKey,
                    format!("no metrics for supervisor `{}`", s.supervisor),
                )
            })
        })
        .collect::<Result<_>>()?;
    let rows = &rows;
    let mut jobs: Vec<(Figure, Job)> = Vec::new();
    let fig = |file: String, caption: String| Figure {
        caption,
        file: format!("figures/{file}"),
    };
    for s in series {
        let stem = file_stem(&s.supervisor);
        let p = fig_dir.join(format!("{stem}_outputs.png"));
        jobs.push((
            fig(
                format!("{stem}_outputs.png"),
                format!(
                    "{}: plant output, demand and subsystem contributions",
                    s.supervisor
                ),
            ),
            Box::new(move || figures::outputs(&p, meta, s)),
        ));
        if meta.has_solar {
            let p = fig_dir.join(format!("{stem}_solar.png"));
            jobs.push((
                fig(
                    format!("{stem}_solar.png"),
                    format!(
                        "{}: solar available and delivered, DNI and angle of incidence",
                        s.supervisor
                    ),
                ),
                Box::new(move || figures::solar(&p, meta, s)),
            ));
        }
        if meta.has_wind {
            let p = fig_dir.join(format!("{stem}_wind.png"));
            jobs.push((
                fig(
                    format!("{stem}_wind.png"),
                    format!("{}: wind available and delivered, wind speed", s.supervisor),
                ),
                Box::new(move || figures::wind(&p, meta, s)),
            ));
        }
        if meta.soc_limits.is_some() {
            let p = fig_dir.join(format!("{stem}_battery.png"));
            jobs.push((
                fig(
                    format!("{stem}_battery.png"),
                    format!("{}: battery power and SOC", s.supervisor),
                ),
                Box::new(move || figures::battery(&p, meta, s)),
            ));
        }
    }
    let all = &coloured;
    let p = fig_dir.join("compare_output.png");
    jobs.push((
        fig(
            "compare_output.png".into(),
            "plant output of every supervisor over the demand".into(),
        ),
        Box::new(move || figures::compare_output(&p, meta, all)),
    ));
    let p = fig_dir.join("compare_error.png");
    jobs.push((
        fig(
            "compare_error.png".into(),
            "tracking error over time".into(),
        ),
        Box::new(move || figures::compare_error(&p, meta, all)),
    ));
    let p = fig_dir.join("compare_error_cdf.png");
    jobs.push((
        fig(
            "compare_error_cdf.png".into(),
            "distribution of the tracking error".into(),
        ),
        Box::new(move || figures::error_cdf(&p, meta, all)),
    ));
    let p = fig_dir.join("compare_metrics.png");
    jobs.push((
        fig(
            "compare_metrics.png".into(),
            "RMSE, shortfall, curtailment and battery cycles".into(),
        ),
        Box::new(move || figures::metrics_bars(&p, meta, rows)),
    ));
    let p = fig_dir.join("compare_compute.png");
    jobs.push((
        fig(
            "compare_compute.png".into(),
            "supervisor compute time per decision".into(),
        ),
        Box::new(move || figures::compute(&p, meta, all)),
    ));
    run_jobs(jobs)
}

/// Runs the drawing jobs on up to two threads, keeping their order; the drawings, held.
fn run_jobs(jobs: Vec<(Figure, Job)>) -> Result<(Vec<Figure>, Vec<draw::PngFile>)> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 2);
    let (figs, work): (Vec<Figure>, Vec<Job>) = jobs.into_iter().unzip();
    let queue = std::sync::Mutex::new(work.into_iter().enumerate().collect::<Vec<_>>());
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let next = queue.lock().map(|mut q| q.pop()).unwrap_or(None);
                    let Some((i, job)) = next else { break };
                    let r = draw::hold_renames(job);
                    if let Ok(mut out) = results.lock() {
                        out.push((i, r));
                    }
                }
            });
        }
    });
    let mut results = results
        .into_inner()
        .map_err(|_| Error::internal("a drawing thread panicked"))?;
    results.sort_by_key(|(i, _)| *i);
    if results.len() != figs.len() {
        return Err(Error::internal("a drawing thread panicked"));
    }
    let mut held = Vec::with_capacity(results.len());
    for (_, (r, drawn)) in results {
        r?;
        held.extend(drawn);
    }
    Ok((figs, held))
}

/// The summary's Markdown body after the scenario section: metrics table, figures, command.
pub fn summary_body(rows: &[(String, Metrics)], figures: &[Figure], command: &str) -> String {
    let mut md = String::from(
        "\n## Metrics\n\n| supervisor | RMSE kW | RMSE % | MAE kW | max \\|e\\| kW | within ±2 % | shortfall MWh | surplus MWh | curtailment MWh | cycles | mode switches | SOC range | PJM score | fallbacks | median µs | p99 µs |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    // A metric a run has not (no reference: no tracking) is a dash, not NaN.
    let f = |v: f64, digits: usize| {
        if v.is_finite() {
            format!("{v:.digits$}")
        } else {
            "–".to_string()
        }
    };
    for (name, m) in rows {
        let within = if m.within_2pct_share.is_finite() {
            format!("{:.1} %", 100.0 * m.within_2pct_share)
        } else {
            "–".to_string()
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.4} | {} | {:.4}–{:.4} | {} | {} | {:.2} | {:.2} |\n",
            name,
            f(m.rmse_kw, 1),
            f(m.rmse_pct, 2),
            f(m.mae_kw, 1),
            f(m.max_abs_error_kw, 1),
            within,
            f(m.shortfall_mwh, 3),
            f(m.surplus_mwh, 3),
            m.curtailment_mwh,
            m.battery_cycles,
            m.mode_switches,
            m.soc_min,
            m.soc_max,
            m.pjm_score.map_or("–".into(), |s| format!("{s:.3}")),
            m.fallbacks,
            m.compute_median_us,
            m.compute_p99_us
        ));
    }
    md.push_str(
        "\nPJM score: mean over hours of the 5-min accuracy, delay and precision scores (see `src/metrics/pjm.rs` for every choice made); ≥ 0.75 passes.\n",
    );
    if rows.iter().any(|(_, m)| m.poi_excess_mwh.is_some()) {
        // The plant has an export limit: what went above it, and for how long.
        let tracked = rows.iter().any(|(_, m)| m.rmse_kw.is_finite());
        md.push_str(if tracked {
            "\nUnder the export limit at the point of interconnection (the tracking metrics above are against the reference min(demand, limit in force)):\n"
        } else {
            "\nUnder the export limit at the point of interconnection (the run has no demand: the limit is the reference):\n"
        });
        md.push_str(
            "\n| supervisor | export above the limit, MWh | time above it, s |\n|---|---|---|\n",
        );
        for (name, m) in rows {
            md.push_str(&format!(
                "| {} | {} | {} |\n",
                name,
                m.poi_excess_mwh.map_or("–".into(), |v| format!("{v:.4}")),
                m.poi_violation_s.map_or("–".into(), |v| format!("{v:.2}")),
            ));
        }
    }
    if !figures.is_empty() {
        md.push_str("\n## Figures\n");
        // The comparisons first: they are what a reader opens the report for.
        let (cmp, per): (Vec<&Figure>, Vec<&Figure>) = figures
            .iter()
            .partition(|f| f.file.starts_with("figures/compare_"));
        for f in cmp.into_iter().chain(per) {
            md.push_str(&format!(
                "\n### {}\n\n![{}]({})\n",
                f.caption, f.caption, f.file
            ));
        }
    }
    md.push_str(&format!(
        "\nProduced by `{command}` (workbench {}).\n",
        crate::VERSION
    ));
    md
}

/// Writes `report.json`.
pub fn write_meta(dir: &Path, meta: &ReportMeta) -> Result<()> {
    let json = serde_json::to_string_pretty(meta).map_err(|e| Error::internal(e.to_string()))?;
    crate::files::write_atomic(&dir.join("report.json"), (json + "\n").as_bytes())
}

/// Redraws a report directory written by `hwb compare` from its `report.json`, `metrics.json`
/// and `traces/`; rewrites the figures and `summary.md`. Returns the figures and the wall time
/// of the drawing, s.
pub fn replot(dir: &Path) -> Result<(Vec<Figure>, f64)> {
    let meta_path = dir.join("report.json");
    let text = crate::files::read_document(&meta_path)?;
    let meta: ReportMeta = serde_json::from_str(&text).map_err(|e| {
        Error::new(ErrorKind::InvalidValue, format!("not a report.json: {e}"))
            .in_file(&meta_path)
            .at_line(e.line())
    })?;
    // A report folder is input too: names become file names, numbers size the axes.
    let meta_err = |field: String, e: Error| {
        let line = crate::error::json_line(&text, &field);
        let mut e = e.in_file(&meta_path);
        e.field = Some(field);
        match line {
            Some(l) => e.at_line(l),
            None => e,
        }
    };
    let mut trace_bytes = Vec::new();
    for (i, name) in meta.supervisors.iter().enumerate() {
        crate::scenario::require_identifier("supervisors", name)
            .map_err(|e| meta_err(format!("supervisors[{i}]"), e))?;
        if meta.supervisors[..i].contains(name) {
            return Err(meta_err(
                format!("supervisors[{i}]"),
                Error::invalid("supervisors", format!("`{name}` is listed twice")),
            ));
        }
        let trace = trace_file(dir, name);
        if trace.is_file() {
            let counts = if trace.extension().is_some_and(|e| e == "parquet") {
                // Read as the 14 columns a CSV of the same rows would be parsed into.
                let (bytes, rows) = crate::sim::parquet::parquet_counts(&trace)?;
                (bytes, rows, rows.saturating_mul(13), 14)
            } else {
                crate::data::scan_counts(&trace)?
            };
            trace_bytes.push((trace.clone(), counts));
        }
    }
    crate::budget::check_replot(&trace_bytes)?;
    crate::time::parse_iso8601(&meta.figure.start_utc, 0.0, None).map_err(|m| {
        meta_err(
            "figure.start_utc".into(),
            Error::new(ErrorKind::BadTimestamp, m),
        )
    })?;
    crate::scenario::require_identifier("scenario", &meta.figure.scenario)
        .map_err(|e| meta_err("figure.scenario".into(), e))?;
    let duration = crate::limits::Limit {
        key: "figure.duration_s",
        lo: 0.0,
        lo_open: true,
        hi: crate::limits::TIME_MAX_S,
        unit: "s",
    };
    duration
        .check("figure.duration_s", meta.figure.duration_s)
        .map_err(|e| meta_err("figure.duration_s".into(), e))?;
    if let Some((lo, hi)) = meta.figure.soc_limits
        && !(0.0 <= lo && lo < hi && hi <= 1.0)
    {
        return Err(meta_err(
            "figure.soc_limits".into(),
            Error::new(
                ErrorKind::OutOfRange,
                format!("[{lo}, {hi}] is not a SOC range"),
            ),
        ));
    }
    let metrics_path = dir.join("metrics.json");
    let text = crate::files::read_document(&metrics_path)?;
    let bad = |msg: String, line: usize| {
        Error::new(ErrorKind::InvalidValue, msg)
            .in_file(&metrics_path)
            .at_line(line)
    };
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}"), e.line()))?;
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for name in &meta.supervisors {
        let m = v
            .get("supervisors")
            .and_then(|s| s.get(name))
            .ok_or_else(|| bad(format!("no metrics for supervisor `{name}`"), 1))?;
        let m: Metrics = serde_json::from_value(m.clone())
            .map_err(|e| bad(format!("metrics of `{name}`: {e}"), 1))?;
        rows.push((name.clone(), m));
        let trace = trace_file(dir, name);
        if !trace.is_file() {
            return Err(Error::new(
                ErrorKind::Io,
                format!(
                    "no trace for supervisor `{name}` (was the report written with --no-trace?)"
                ),
            )
            .in_file(&trace));
        }
        series.push(Series::read_trace(&trace, name)?);
    }
    let t = std::time::Instant::now();
    let figs = render(dir, &meta.figure, &series, &rows)?;
    let wall = t.elapsed().as_secs_f64();
    let md = format!(
        "{}{}",
        meta.header_md,
        summary_body(&rows, &figs, &meta.command)
    );
    crate::files::write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok((figs, wall))
}
