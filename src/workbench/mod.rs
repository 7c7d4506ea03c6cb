//! Running supervisors on a scenario and writing what comes out: traces, metrics, summaries.

use crate::error::{Error, ErrorKind, Result};
use crate::files;
use crate::forecast::ForecastBuilder;
use crate::metrics::Metrics;
use crate::plant::{PlantSeries, PlantTables, SeriesStream};
use crate::scenario::{Inputs, Scenario, SupervisorEntry, build_inputs};
use crate::sim::{self, RunOutcome, TraceBuffer};
use crate::supervisor;
use std::path::{Path, PathBuf};

mod commit;
mod decide;
mod engine;
mod outputs;
mod stepper;
mod study;
use commit::{Gate, PendingTraces, waited};
pub use decide::{DecideOutput, decide, parse_observation, parse_state};
pub use engine::{InputMode, LONG_RUN_DAYS, STREAM_SEGMENT_S, streams_inputs};
use engine::{LiveRun, ahead_steps, check_misses, run_entries_pending, segment_steps};
pub use outputs::{figure_meta, summary_header, summary_markdown, write_metrics};
pub use stepper::Stepper;
pub use study::{StudyRow, forecast_study, study_csv, study_markdown};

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
pub use crate::forecast::build as build_forecast;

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
    let tables = PlantTables::read(sc)?;
    let plant_series = PlantSeries::build(sc, &tables, inputs)?;
    run_prepared(sc, &tables, inputs, &plant_series, entry, sink, series)
}

/// [`run_entry`] on the plant's series already derived from `inputs` (runs sharing the inputs
/// and the plant — a sweep's runs of one seed — derive them once).
pub fn run_entry_on(
    sc: &Scenario,
    inputs: &Inputs,
    plant_series: &PlantSeries,
    entry: &SupervisorEntry,
    sink: &TraceSink,
) -> Result<RunResult> {
    let tables = PlantTables::read(sc)?;
    run_prepared(sc, &tables, inputs, plant_series, entry, sink, false)
}

/// One entry's run on the whole inputs, everything read and derived.
fn run_prepared(
    sc: &Scenario,
    tables: &PlantTables,
    inputs: &Inputs,
    plant_series: &PlantSeries,
    entry: &SupervisorEntry,
    sink: &TraceSink,
    series: bool,
) -> Result<RunResult> {
    let gate = std::sync::Arc::new(Gate::default());
    let mut live = LiveRun::new(sc, tables, entry, sink, series, &supervisor::build, &gate)?;
    live.advance(sc, tables, inputs, plant_series, inputs.n)?;
    let (result, commit) = live.finish()?;
    waited((
        result,
        PendingTraces {
            commits: commit.into_iter().collect(),
            gate,
        },
    ))
}

/// How traces are written (`--trace-format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceFormat {
    /// CSV, the default.
    #[default]
    Csv,
    /// Parquet ([`sim::parquet`]).
    Parquet,
}

impl TraceFormat {
    /// The file extension of a trace in this format.
    pub fn extension(self) -> &'static str {
        match self {
            TraceFormat::Csv => "csv",
            TraceFormat::Parquet => "parquet",
        }
    }
}

pub fn run_entries(
    sc: &Scenario,
    entries: &[&SupervisorEntry],
    sinks: &[TraceSink],
    series: bool,
    mode: InputMode,
) -> Result<Vec<RunResult>> {
    run_entries_with(sc, entries, sinks, series, mode, &supervisor::build)
}

/// What builds a supervisor from its entry (`supervisor::build`, or a test's wrapper).
pub type Builder = dyn Fn(&SupervisorEntry, &Scenario) -> Result<Box<dyn supervisor::Supervisor>>;

/// [`run_entries`] with the supervisors made by `build` (a test wraps the shipped ones).
pub fn run_entries_with(
    sc: &Scenario,
    entries: &[&SupervisorEntry],
    sinks: &[TraceSink],
    series: bool,
    mode: InputMode,
    build: &Builder,
) -> Result<Vec<RunResult>> {
    waited(run_entries_pending(
        sc, entries, sinks, series, mode, build,
    )?)
}

/// [`run_entries_with`], returning before the trace files are committed.
/// What [`compare`] produced.
pub struct Comparison {
    /// Every supervisor's run.
    pub results: Vec<RunResult>,
    /// The figures drawn.
    pub figures: Vec<crate::report::Figure>,
    /// Wall time of drawing them, s (`None` without figures).
    pub draw_s: Option<f64>,
}

/// `hwb compare`: runs every supervisor of `sc` on the same inputs and writes the report into
/// `dir` — `metrics.{json,csv}`, traces (unless `no_trace`), figures and `report.json` (unless
/// `no_figures`) and `summary.md`, which names `command` as what produced it.
pub fn compare(
    sc: &Scenario,
    dir: &Path,
    no_trace: bool,
    no_figures: bool,
    command: &str,
) -> Result<Comparison> {
    compare_as(sc, dir, no_trace, no_figures, command, TraceFormat::Csv)
}

/// [`compare`], writing the traces in `format`.
pub fn compare_as(
    sc: &Scenario,
    dir: &Path,
    no_trace: bool,
    no_figures: bool,
    command: &str,
    format: TraceFormat,
) -> Result<Comparison> {
    let trace_dir = (!no_trace).then(|| dir.join("traces"));
    let (mut results, pending) =
        run_many_pending(sc, &[], trace_dir.as_deref(), format, false, !no_figures)?;
    let rows: Vec<(String, Metrics)> = results
        .iter()
        .map(|r| (r.supervisor.clone(), r.metrics.clone()))
        .collect();
    // Only the figures are drawn while the traces are still being committed, and both outcomes
    // are awaited before anything else is written: a failed trace is the command's error even
    // when drawing failed too, and the metrics are not rewritten beside it.
    let drawn = (!no_figures).then(|| {
        let series: Vec<crate::report::Series> =
            results.iter_mut().filter_map(|r| r.series.take()).collect();
        let meta = crate::report::ReportMeta {
            figure: figure_meta(sc),
            header_md: summary_header(sc),
            supervisors: results.iter().map(|r| r.supervisor.clone()).collect(),
            command: command.to_string(),
        };
        let t = std::time::Instant::now();
        // Drawn while the last traces are synced; moved into place after them.
        let figures = crate::report::render_held(dir, &meta.figure, &series, &rows);
        (figures, t.elapsed().as_secs_f64(), meta)
    });
    pending.wait()?;
    let (figures, draw_s, meta) = match drawn {
        Some((figures, s, meta)) => {
            let (figures, held) = figures?;
            crate::report::draw::commit_held(held)?;
            (figures, Some(s), Some(meta))
        }
        None => (Vec::new(), None, None),
    };
    write_metrics(dir, sc, &results)?;
    if let Some(m) = &meta {
        crate::report::write_meta(dir, m)?;
    }
    let md = summary_markdown(sc, &results, &figures, command);
    files::write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok(Comparison {
        results,
        figures,
        draw_s,
    })
}

/// Runs the named supervisors (all when `names` is empty) on the same inputs.
pub fn run_many(
    sc: &Scenario,
    names: &[String],
    trace_dir: Option<&Path>,
    keep_traces: bool,
    series: bool,
) -> Result<Vec<RunResult>> {
    run_many_as(sc, names, trace_dir, TraceFormat::Csv, keep_traces, series)
}

/// [`run_many`], writing the traces in `format`.
pub fn run_many_as(
    sc: &Scenario,
    names: &[String],
    trace_dir: Option<&Path>,
    format: TraceFormat,
    keep_traces: bool,
    series: bool,
) -> Result<Vec<RunResult>> {
    waited(run_many_pending(
        sc,
        names,
        trace_dir,
        format,
        keep_traces,
        series,
    )?)
}

/// [`run_many_as`], returning before the trace files are committed.
fn run_many_pending(
    sc: &Scenario,
    names: &[String],
    trace_dir: Option<&Path>,
    format: TraceFormat,
    keep_traces: bool,
    series: bool,
) -> Result<(Vec<RunResult>, PendingTraces)> {
    let ext = format.extension();
    // A trace of the same supervisor left in the other format by an earlier run into this
    // directory would be stale beside the new one (and `hwb plot` prefers the CSV): removed.
    if let Some(d) = trace_dir {
        let other = match format {
            TraceFormat::Csv => TraceFormat::Parquet,
            TraceFormat::Parquet => TraceFormat::Csv,
        }
        .extension();
        for e in sc.spec.supervisor.iter() {
            let old = d.join(format!("{}.{other}", e.name));
            if old.is_file() {
                match std::fs::remove_file(&old) {
                    // Another run into the same folder removed it first.
                    Err(x) if x.kind() != std::io::ErrorKind::NotFound => {
                        return Err(Error::io(&old, &x));
                    }
                    _ => {}
                }
            }
        }
    }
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
    crate::budget::check_run(
        sc,
        &entries,
        crate::budget::Outputs {
            traces: trace_dir.is_some(),
            figures: series,
            in_memory: keep_traces,
        },
    )?;
    let sinks: Vec<TraceSink> = entries
        .iter()
        .map(|e| match (trace_dir, keep_traces) {
            (Some(d), true) => TraceSink::Both(d.join(format!("{}.{ext}", e.name))),
            (Some(d), false) => TraceSink::File(d.join(format!("{}.{ext}", e.name))),
            (None, true) => TraceSink::Memory,
            (None, false) => TraceSink::None,
        })
        .collect();
    run_entries_pending(
        sc,
        &entries,
        &sinks,
        series,
        InputMode::Auto,
        &supervisor::build,
    )
}

/// What the fuzzers push a scenario text through (`path` anchors its relative data paths):
/// parsing, validation, input building, the plant, and — when it is short (at most 20 000
/// steps) — every supervisor whole, then all in lockstep on streamed inputs. Errors are
/// expected and ignored; only a panic is a finding.
pub fn exercise(text: &str, path: &Path) {
    let Ok(sc) = Scenario::from_text(text, path) else {
        return;
    };
    if sc.n_steps > 20_000 {
        return;
    }
    let Ok(inputs) = build_inputs(&sc) else {
        return;
    };
    let Ok(plant_series) =
        PlantTables::read(&sc).and_then(|t| PlantSeries::build(&sc, &t, &inputs))
    else {
        return;
    };
    if crate::plant::Plant::new(&sc, &inputs, &plant_series).is_err() {
        return;
    }
    for e in &sc.spec.supervisor {
        let _ = run_entry(&sc, &inputs, e, &TraceSink::None);
    }
    let entries: Vec<&SupervisorEntry> = sc.spec.supervisor.iter().collect();
    let sinks = vec![TraceSink::None; entries.len()];
    let _ = run_entries(
        &sc,
        &entries,
        &sinks,
        false,
        InputMode::Stream { segment_steps: 97 },
    );
}

#[cfg(test)]
mod tests {
    use super::commit::Commit;
    use super::*;
    use crate::sim::Observer;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A trace writer whose finish sleeps `ms`, counts itself done and fails when `fail`, or
    /// writes `dest` (synced, not yet in place).
    struct FakeWriter {
        ms: u64,
        fail: bool,
        dest: Option<std::path::PathBuf>,
        done: &'static AtomicUsize,
    }

    impl Observer for FakeWriter {
        fn on_step(&mut self, _: &sim::Row, _: &crate::plant::Plant) -> Result<()> {
            Ok(())
        }
    }

    impl sim::FileObserver for FakeWriter {
        fn finish_synced(&mut self) -> Result<Option<files::SyncedFile>> {
            std::thread::sleep(std::time::Duration::from_millis(self.ms));
            self.done.fetch_add(1, Ordering::SeqCst);
            if self.fail {
                return Err(Error::new(ErrorKind::Io, format!("{} ms failed", self.ms)));
            }
            match &self.dest {
                Some(d) => {
                    let mut f = files::AtomicFile::create(d)?;
                    std::io::Write::write_all(&mut f, b"whole\n").map_err(|e| Error::io(d, &e))?;
                    f.sync().map(Some)
                }
                None => Ok(None),
            }
        }
    }

    fn fake(
        ms: u64,
        fail: bool,
        dest: Option<&Path>,
        done: &'static AtomicUsize,
    ) -> Box<FakeWriter> {
        Box::new(FakeWriter {
            ms,
            fail,
            dest: dest.map(Path::to_path_buf),
            done,
        })
    }

    #[test]
    fn pending_traces_are_all_joined_and_report_the_first_failure_in_order() {
        static DONE: AtomicUsize = AtomicUsize::new(0);
        let gate = std::sync::Arc::new(Gate::default());
        let start = |ms, fail| Commit::start("x", fake(ms, fail, None, &DONE), &gate).unwrap();
        // The second fails before the first ends, the third before both: the second is reported.
        let p = PendingTraces {
            commits: vec![start(60, false), start(30, true), start(1, true)],
            gate: gate.clone(),
        };
        let e = p.wait().expect_err("a failed commit was not reported");
        assert!(e.to_string().contains("30 ms failed"), "{e}");
        assert_eq!(DONE.load(Ordering::SeqCst), 3);
        // Dropped without waiting: joined before the drop returns.
        let gate = std::sync::Arc::new(Gate::default());
        drop(PendingTraces {
            commits: vec![Commit::start("d", fake(60, false, None, &DONE), &gate).unwrap()],
            gate,
        });
        assert_eq!(DONE.load(Ordering::SeqCst), 4);
        let gate = std::sync::Arc::new(Gate::default());
        assert!(
            PendingTraces {
                commits: Vec::new(),
                gate
            }
            .wait()
            .is_ok()
        );
    }

    /// Only a released group puts its synced files in place; a group dropped before its
    /// release (a run of it failed) leaves neither the files nor their temporaries, even for
    /// the runs that had finished.
    #[test]
    fn synced_traces_go_into_place_only_when_their_group_is_released() {
        static DONE: AtomicUsize = AtomicUsize::new(0);
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
        let group = |release: bool| {
            let gate = std::sync::Arc::new(Gate::default());
            let p = PendingTraces {
                commits: vec![
                    Commit::start("a", fake(1, false, Some(&a), &DONE), &gate).unwrap(),
                    Commit::start("b", fake(40, false, Some(&b), &DONE), &gate).unwrap(),
                ],
                gate,
            };
            // The first has surely synced (and waits at the gate) by now.
            std::thread::sleep(std::time::Duration::from_millis(20));
            assert!(
                !a.exists() && !b.exists(),
                "a file went into place before the release"
            );
            if release {
                p.release();
            }
            drop(p);
        };
        group(false);
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(left.is_empty(), "a dropped group left files: {left:?}");
        group(true);
        assert_eq!(std::fs::read(&a).unwrap(), b"whole\n");
        assert_eq!(std::fs::read(&b).unwrap(), b"whole\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
