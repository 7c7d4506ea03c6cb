//! Running supervisors on a scenario and writing what comes out: traces, metrics, summaries.
// Parsed numbers reach integers only through `crate::num`'s checked conversions.
#![deny(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_possible_wrap
)]

use crate::error::{Error, ErrorKind, Result};
use crate::files;
use crate::forecast::ForecastBuilder;
use crate::metrics::{self, Metrics, MetricsAccumulator};
use crate::plant::{PlantSeries, PlantTables, SeriesStream};
use crate::scenario::{Inputs, Scenario, SupervisorEntry, build_inputs};
use crate::sim::{self, CsvTraceWriter, Observer, RunOutcome, TraceBuffer};
use crate::supervisor;
use std::path::{Path, PathBuf};

mod decide;
mod stepper;
mod study;
pub use decide::{DecideOutput, decide, parse_observation, parse_state};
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

/// Places an error raised while building or running `entry` of `sc` (a supervisor's own
/// checks at reset, say) in the scenario: its file, the entry's key and that key's line.
fn locate_entry(e: Error, sc: &Scenario, entry: &SupervisorEntry) -> Error {
    if e.path.is_some() {
        return e;
    }
    let i = sc
        .spec
        .supervisor
        .iter()
        .position(|x| x.name == entry.name)
        .unwrap_or(0);
    let mut e = e;
    let field = match e.field.take() {
        Some(f) if f.starts_with("supervisor[") => f,
        Some(f) => format!("supervisor[{i}].{f}"),
        None => format!("supervisor[{i}]"),
    };
    let line = super::scenario::line_of_key(&sc.text, &field);
    e.field = Some(field);
    let e = e.in_file(&sc.path);
    match line {
        Some(l) => e.at_line(l),
        None => e,
    }
}

/// A supervisor entry's run: built and waiting for its first window, then in progress.
struct LiveRun<'e> {
    entry: &'e SupervisorEntry,
    forecasts: ForecastBuilder,
    phase: Option<Phase>,
    /// Wall time per step of its last advance, s: how [`advance_all`] orders the runs.
    step_s: Option<f64>,
    /// Its trace file being finished, once the run has taken its last step.
    commit: Option<Commit>,
    /// Whether its group's trace files go into place.
    gate: std::sync::Arc<Gate>,
}

/// Where a [`LiveRun`] is.
enum Phase {
    /// Built, not started (its supervisor and sinks wait for the first window).
    Ready(Box<dyn supervisor::Supervisor>, Box<Sinks>),
    /// Started: the stepper owns them.
    Running(Box<sim::Stepper<'static, Sinks>>),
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

/// The writer of a trace file: Parquet for a `.parquet` path, CSV otherwise.
fn trace_writer(path: &Path, per_turbine: bool) -> Box<dyn sim::FileObserver> {
    if path.extension().is_some_and(|e| e == "parquet") {
        Box::new(sim::parquet::ParquetTraceWriter::new(path, per_turbine))
    } else {
        Box::new(CsvTraceWriter::new(path, per_turbine))
    }
}

/// What a run's rows go to.
struct Sinks {
    acc: MetricsAccumulator,
    buf: TraceBuffer,
    keep: bool,
    writer: Option<Box<dyn sim::FileObserver>>,
    rec: Option<crate::report::SeriesRecorder>,
}

impl Sinks {
    /// Every sink in use, in a fixed order (the trace writer only when `writer`).
    fn each(
        &mut self,
        writer: bool,
        mut f: impl FnMut(&mut dyn Observer) -> Result<()>,
    ) -> Result<()> {
        f(&mut self.acc)?;
        if self.keep {
            f(&mut self.buf)?;
        }
        if let Some(w) = self.writer.as_mut().filter(|_| writer) {
            f(w.as_mut())?;
        }
        if let Some(r) = self.rec.as_mut() {
            f(r)?;
        }
        Ok(())
    }
}

impl Observer for Sinks {
    fn on_start(&mut self, info: &sim::RunInfo) -> Result<()> {
        self.each(true, |o| o.on_start(info))
    }
    fn on_step(&mut self, row: &sim::Row, plant: &crate::plant::Plant) -> Result<()> {
        self.acc.on_step(row, plant)?;
        if self.keep {
            self.buf.on_step(row, plant)?;
        }
        if let Some(w) = self.writer.as_mut() {
            w.on_step(row, plant)?;
        }
        if let Some(r) = self.rec.as_mut() {
            r.on_step(row, plant)?;
        }
        Ok(())
    }
    /// Finishes every sink but the trace writer, whose finish (the CSV blocks still to format,
    /// then the fsync, which waits on the disk) [`LiveRun::start_commit`] hands to its own
    /// thread.
    fn on_finish(&mut self) -> Result<()> {
        self.each(false, |o| o.on_finish())
    }
}

impl<'e> LiveRun<'e> {
    fn new(
        sc: &Scenario,
        tables: &PlantTables,
        entry: &'e SupervisorEntry,
        sink: &TraceSink,
        series: bool,
        build: &Builder,
        gate: &std::sync::Arc<Gate>,
    ) -> Result<Self> {
        let per_turbine = sc.spec.output.per_turbine;
        let sinks = Sinks {
            acc: MetricsAccumulator::new(),
            buf: TraceBuffer::new(per_turbine),
            keep: matches!(sink, TraceSink::Memory | TraceSink::Both(_)),
            writer: match sink {
                TraceSink::File(p) | TraceSink::Both(p) => Some(trace_writer(p, per_turbine)),
                _ => None,
            },
            rec: series.then(|| crate::report::SeriesRecorder::new(&entry.name)),
        };
        Ok(LiveRun {
            entry,
            forecasts: ForecastBuilder::new(sc, entry, tables),
            phase: Some(Phase::Ready(build(entry, sc)?, Box::new(sinks))),
            step_s: None,
            commit: None,
            gate: gate.clone(),
        })
    }

    /// How far ahead the supervisor reads its forecast ([`supervisor::Supervisor::lookahead_s`]).
    fn lookahead_s(&self) -> Option<f64> {
        match &self.phase {
            Some(Phase::Ready(sup, _)) => sup.lookahead_s(),
            _ => None,
        }
    }

    /// Simulates up to step `upto` on the window `inputs` (starting the run at its first call:
    /// the plant is built and the supervisor reset on the first window).
    fn advance(
        &mut self,
        sc: &Scenario,
        tables: &PlantTables,
        inputs: &Inputs,
        plant_series: &PlantSeries,
        upto: usize,
    ) -> Result<()> {
        let forecast = self.forecasts.build(sc, inputs, plant_series)?;
        let stepper = match self.phase.take() {
            Some(Phase::Ready(sup, sinks)) => {
                let plant = crate::plant::Plant::with_tables(sc, inputs, plant_series, tables)?;
                let spec = sim::RunSpec::new(sc, inputs, self.entry);
                self.phase
                    .insert(Phase::Running(Box::new(sim::Stepper::start(
                        spec,
                        plant,
                        sup,
                        *sinks,
                        forecast.as_ref(),
                    )?)))
            }
            Some(p @ Phase::Running(_)) => self.phase.insert(p),
            None => return Err(Error::internal("a run advanced after it failed")),
        };
        match stepper {
            Phase::Running(s) => s.advance(inputs, plant_series, forecast.as_ref(), upto),
            Phase::Ready(..) => Err(Error::internal("a run advanced before it started")),
        }
    }

    fn started(&self) -> bool {
        matches!(self.phase, Some(Phase::Running(_)))
    }

    /// Whether the run has taken its last step.
    fn is_done(&self) -> bool {
        matches!(&self.phase, Some(Phase::Running(s)) if s.is_done())
    }

    /// Hands the trace file's finish to its own thread once the run has taken its last step
    /// (the CSV blocks still to format, the fsync): it then waits on the disk while the other
    /// runs of the group still compute, where it used to start only after the last of them.
    /// The file goes into place only when the group's gate opens.
    fn start_commit(&mut self) -> Result<()> {
        if self.commit.is_some() {
            return Ok(());
        }
        let Some(Phase::Running(s)) = self.phase.as_mut() else {
            return Ok(());
        };
        if let Some(w) = s.observers_mut().writer.take() {
            self.commit = Some(Commit::start(&self.entry.name, w, &self.gate)?);
        }
        Ok(())
    }

    /// The run's result, and the commit of its trace file (if it writes one), started on its
    /// own thread.
    fn finish(mut self) -> Result<(RunResult, Option<Commit>)> {
        self.start_commit()?;
        let Some(Phase::Running(stepper)) = self.phase.take() else {
            return Err(Error::internal("run finished before it started"));
        };
        let (outcome, s) = stepper.finish()?;
        Ok((
            RunResult {
                supervisor: self.entry.name.clone(),
                metrics: s.acc.finish(),
                outcome,
                trace: s.keep.then_some(s.buf),
                series: s.rec.map(|r| r.series),
            },
            self.commit.take(),
        ))
    }
}

/// Whether a group's synced trace files go into place, decided once for all of them: yes when
/// every run of the group finished its steps, no when a run failed or the group was dropped
/// (the temporaries are then removed), so a failed run puts none of its group's files in place.
/// Once it is open each file goes into place as soon as it is synced: a trace that then fails
/// to write (a full disk) is reported, and the others of the group are already in place.
#[derive(Default)]
pub(crate) struct Gate {
    open: std::sync::Mutex<Option<bool>>,
    decided: std::sync::Condvar,
}

impl Gate {
    /// Decides; the first decision stands.
    fn decide(&self, open: bool) {
        let mut g = self.open.lock().unwrap_or_else(|p| p.into_inner());
        if g.is_none() {
            *g = Some(open);
        }
        drop(g);
        self.decided.notify_all();
    }

    /// Waits for the decision.
    fn wait(&self) -> bool {
        let mut g = self.open.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            match *g {
                Some(open) => return open,
                None => g = self.decided.wait(g).unwrap_or_else(|p| p.into_inner()),
            }
        }
    }
}

/// A trace file being finished on its own thread: written and synced at once, renamed into
/// place when its group's [`Gate`] opens. Dropped unjoined, it closes the gate if it is still
/// undecided (the group did not finish) and joins the thread, so no file is written after the
/// drop returns.
pub(crate) struct Commit {
    name: String,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
    gate: std::sync::Arc<Gate>,
}

impl Commit {
    /// Starts finishing `w`, the trace of run `name`.
    fn start(
        name: &str,
        mut w: Box<dyn sim::FileObserver>,
        gate: &std::sync::Arc<Gate>,
    ) -> Result<Commit> {
        let g = gate.clone();
        let thread = std::thread::Builder::new()
            .name(format!("commit {name}"))
            .spawn(move || {
                let synced = w.finish_synced()?;
                drop(w);
                match synced {
                    Some(f) if g.wait() => f.persist(),
                    // Dropped: the temporary is removed.
                    _ => Ok(()),
                }
            })
            .map_err(|e| {
                // The writer went with the closure: its temporary is removed.
                Error::new(
                    ErrorKind::Io,
                    format!("could not start a thread to write the trace of `{name}`: {e}"),
                )
            })?;
        Ok(Commit {
            name: name.to_string(),
            thread: Some(thread),
            gate: gate.clone(),
        })
    }

    /// Waits for the thread: its outcome.
    fn join(mut self) -> Result<()> {
        match self.thread.take() {
            Some(h) => h.join().unwrap_or_else(|_| {
                Err(Error::internal(format!(
                    "writing the trace of `{}` panicked",
                    self.name
                )))
            }),
            None => Ok(()),
        }
    }
}

impl Drop for Commit {
    fn drop(&mut self) {
        if let Some(h) = self.thread.take() {
            self.gate.decide(false);
            let _ = h.join();
        }
    }
}

/// Trace files still being committed (each on its own thread) while the caller goes on:
/// `compare` draws its figures meanwhile, since five day-long traces wait up to half a second
/// on the disk. [`PendingTraces::wait`] joins them and reports the first failure; dropped
/// unwaited, it still joins them, so no file is written after the caller returns.
#[must_use = "wait() reports whether the traces were written"]
pub(crate) struct PendingTraces {
    commits: Vec<Commit>,
    gate: std::sync::Arc<Gate>,
}

impl PendingTraces {
    /// Lets the synced files go into place as soon as each is ready (the group finished).
    fn release(&self) {
        self.gate.decide(true);
    }

    /// Waits for every commit; the first error in the scenario's order.
    pub(crate) fn wait(mut self) -> Result<()> {
        self.release();
        let mut first = Ok(());
        for c in self.commits.drain(..) {
            let r = c.join();
            if first.is_ok() {
                first = r;
            }
        }
        first
    }
}

/// The value of a call that returned `pending` commits, once they are all written.
fn waited<T>((value, pending): (T, PendingTraces)) -> Result<T> {
    pending.wait()?;
    Ok(value)
}

pub use crate::scenario::STREAM_SEGMENT_S;

/// Simulated days beyond which `run`, `compare` and `check` show progress.
pub const LONG_RUN_DAYS: f64 = 3.0;

/// How a run of several supervisors holds its inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputMode {
    /// Streamed a segment ([`STREAM_SEGMENT_S`]) at a time, whatever the run's length, so its
    /// memory is flat by construction (a run of one segment or less is one window).
    Auto,
    /// All steps built before the first is simulated.
    Whole,
    /// Generated as the run goes, advancing `segment_steps` at a time and keeping what the
    /// supervisors' forecasts read ahead ([`crate::supervisor::Supervisor::lookahead_s`]).
    Stream {
        /// Steps per window advance.
        segment_steps: usize,
    },
}

/// Steps per window advance of a streamed run of `sc` ([`STREAM_SEGMENT_S`] of simulated time).
fn segment_steps(sc: &Scenario) -> usize {
    crate::num::floor_index((STREAM_SEGMENT_S / sc.dt_s()).ceil(), sc.n_steps.max(1)).max(1)
}

/// Whether a run of `sc` spans more than two input windows (what `hwb run` reports, and when a
/// planner that reads to the run's end is worth a warning).
pub fn streams_inputs(sc: &Scenario) -> bool {
    sc.n_steps > 2 * segment_steps(sc)
}

/// Steps of inputs a window must hold past the current one for a supervisor reading `look`
/// seconds ahead ([`Supervisor::lookahead_s`]): the read, a margin of two supervisory periods
/// and two steps; the whole run when it reads to the end.
///
/// [`Supervisor::lookahead_s`]: crate::supervisor::Supervisor::lookahead_s
fn ahead_steps(sc: &Scenario, entry: &SupervisorEntry, look: Option<f64>) -> usize {
    match look {
        Some(s) => crate::num::floor_index((s / sc.dt_s()).ceil(), sc.n_steps)
            .saturating_add(2 * sc.period_steps(entry) + 2),
        None => sc.n_steps,
    }
}

/// An error when supervisor `name` read the forecast outside the window `x` (its look-ahead
/// is too short): planning on clamped values would be silently wrong.
fn check_misses(x: &Inputs, name: &str) -> Result<()> {
    let misses = x.misses.take();
    if misses == 0 {
        return Ok(());
    }
    Err(Error::internal(format!(
        "supervisor `{name}` read its forecast {misses} times outside the inputs held (steps {} \
         to {}): its lookahead_s is too short",
        x.k0,
        x.end()
    )))
}

/// Runs `entries` of `sc` in lockstep on the same inputs, window by window, so a long run's
/// memory does not grow with its length (traces stream to their files; what stays in memory
/// is what the sinks ask for).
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
fn run_entries_pending(
    sc: &Scenario,
    entries: &[&SupervisorEntry],
    sinks: &[TraceSink],
    series: bool,
    mode: InputMode,
    build: &Builder,
) -> Result<(Vec<RunResult>, PendingTraces)> {
    let n = sc.n_steps;
    let segment = match mode {
        InputMode::Whole => n,
        InputMode::Auto => segment_steps(sc),
        InputMode::Stream { segment_steps } => segment_steps.max(1),
    }
    .max(1);
    // The plant's tables are read once and shared by the input stream, every supervisor's
    // plant and the oracle forecasts.
    let tables = PlantTables::read(sc)?;
    let gate = std::sync::Arc::new(Gate::default());
    let mut runs = entries
        .iter()
        .zip(sinks)
        .map(|(e, sink)| {
            LiveRun::new(sc, &tables, e, sink, series, build, &gate)
                .map_err(|x| locate_entry(x, sc, e))
        })
        .collect::<Result<Vec<_>>>()?;
    // What must be held past a segment's end: the longest look-ahead of the group.
    let looks: Vec<Option<f64>> = runs.iter().map(LiveRun::lookahead_s).collect();
    let ahead = runs
        .iter()
        .zip(&looks)
        .map(|(r, &l)| ahead_steps(sc, r.entry, l))
        .max()
        .unwrap_or(0);
    let streamed = segment < n && streams_inputs(sc);
    let whole_because: Vec<String> = runs
        .iter()
        .zip(&looks)
        .filter(|(_, l)| l.is_none())
        .map(|(r, _)| r.entry.name.clone())
        .collect();
    let mut stream = crate::scenario::InputStream::new(sc)?;
    let mut window = stream.window();
    // The plant's weather-only series follow the window, derived once for every supervisor.
    let mut derive = SeriesStream::new(sc, &tables)?;
    let mut plant_series = derive.window();
    // A run of more than a few simulated days shows its progress (when the CLI asks).
    let days = n as f64 * sc.dt_s() / 86_400.0;
    let show = crate::progress::run_progress() && days > LONG_RUN_DAYS;
    let progress = crate::progress::Progress::new(
        (crate::num::floor_index(days.ceil(), 1 << 40) as u64).max(1),
        &format!("{} ({} supervisors)", sc.name, runs.len()),
        "days",
        show,
    );
    let mut shown_days = 0u64;
    let mut k = 0;
    while k < n || runs.iter().any(|r| !r.started()) {
        let k2 = (k + segment).min(n);
        stream.fill(&mut window, k2.saturating_add(ahead))?;
        derive.fill(&window, &mut plant_series);
        let advanced = advance_all(&mut runs, sc, &tables, &window, &plant_series, k, k2);
        for a in advanced {
            a?;
        }
        window.drop_before(k2);
        plant_series.drop_to(window.k0);
        k = k2;
        let d = crate::num::floor_index(k as f64 * sc.dt_s() / 86_400.0, 1 << 40) as u64;
        if d > shown_days {
            progress.inc(d - shown_days);
            shown_days = d;
        }
    }
    progress.finish();
    let mut results = Vec::with_capacity(runs.len());
    let mut pending = PendingTraces {
        commits: Vec::new(),
        gate,
    };
    for r in runs {
        let (result, commit) = r.finish()?;
        results.push(result);
        pending.commits.extend(commit);
    }
    if streamed && !whole_because.is_empty() {
        // Said once per run of the group, so `hwb run` shows it with the supervisors' warnings.
        for r in results.iter_mut() {
            if whole_because.contains(&r.supervisor) {
                r.outcome.warnings.push(format!(
                    "supervisor `{}` reads its forecast to the run's end (no horizon_s): the \
                     inputs of the whole run stay in memory; a rolling horizon keeps a long \
                     run's memory flat",
                    r.supervisor
                ));
            }
        }
    }
    // Every run finished: the traces go into place as each is synced, while the caller goes on.
    pending.release();
    Ok((results, pending))
}

/// Advances every run from step `k` to `k2` on the shared window and series, in parallel, and
/// returns each run's outcome in the scenario's order (so the error reported is the same
/// whichever thread met it first). Each run reads only the shared inputs and writes only its own
/// plant, sinks and trace, so the bits are those of a serial pass; only the order in which the
/// threads take the runs is chosen here, and only the measured compute times feel it.
///
/// With more runs than threads the slowest go first (longest-processing-time list scheduling):
/// taken in the scenario's order, a slow planner met last ran alone on one core while the other
/// idled (`day_realistic`'s rolling dispatch: 0.6 s of one idle core out of 2.3 s). The order
/// comes from each run's wall time per step over its previous advance; on the first window,
/// which has none, every run first advances a sixteenth of the way to measure it.
fn advance_all(
    runs: &mut [LiveRun],
    sc: &Scenario,
    tables: &PlantTables,
    window: &Inputs,
    plant_series: &PlantSeries,
    k: usize,
    k2: usize,
) -> Vec<Result<()>> {
    use rayon::prelude::*;
    let step = |r: &mut LiveRun, from: usize, upto: usize| -> Result<()> {
        let t = std::time::Instant::now();
        let entry = r.entry;
        r.advance(sc, tables, window, plant_series, upto)
            .map_err(|x| locate_entry(x, sc, entry))?;
        if r.is_done() {
            r.start_commit()?;
        }
        if upto > from {
            r.step_s = Some(t.elapsed().as_secs_f64() / (upto - from) as f64);
        }
        check_misses(window, &entry.name)
    };
    let threads = rayon::current_num_threads().max(1);
    if runs.len() <= threads {
        return runs.par_iter_mut().map(|r| step(r, k, k2)).collect();
    }
    let mut from = k;
    let mut early: Vec<Option<Error>> = runs.iter().map(|_| None).collect();
    /// Below this many steps a window is not worth measuring first.
    const PROBE_MIN_STEPS: usize = 256;
    if runs.iter().any(|r| r.step_s.is_none()) && k2 - k >= PROBE_MIN_STEPS {
        let probe = k + (k2 - k) / 16;
        let probed: Vec<Result<()>> = runs.par_iter_mut().map(|r| step(r, k, probe)).collect();
        for (e, p) in early.iter_mut().zip(probed) {
            *e = p.err();
        }
        from = probe;
    }
    // Slowest first; a run not measured (a short window) goes first, in the scenario's order.
    let mut order: Vec<usize> = (0..runs.len()).filter(|&i| early[i].is_none()).collect();
    order.sort_by(|&a, &b| {
        let cost = |i: usize| runs[i].step_s.unwrap_or(f64::INFINITY);
        cost(b).total_cmp(&cost(a)).then(a.cmp(&b))
    });
    /// A run and its outcome, taken by one thread.
    type Slot<'a, 'e> = std::sync::Mutex<(&'a mut LiveRun<'e>, Option<Result<()>>)>;
    let slots: Vec<Slot> = runs
        .iter_mut()
        .map(|r| std::sync::Mutex::new((r, None)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    rayon::scope(|s| {
        for _ in 0..threads.min(order.len()) {
            s.spawn(|_| {
                loop {
                    let j = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&i) = order.get(j) else { break };
                    // Each slot is taken by one thread only: the lock is never contended.
                    let mut slot = slots[i].lock().unwrap_or_else(|p| p.into_inner());
                    let (r, out) = &mut *slot;
                    *out = Some(step(r, from, k2));
                }
            });
        }
    });
    slots
        .into_iter()
        .zip(early)
        .map(|(slot, e)| {
            let (_, out) = slot.into_inner().unwrap_or_else(|p| p.into_inner());
            match e {
                Some(e) => Err(e),
                None => out.unwrap_or_else(|| Err(Error::internal("a run was not advanced"))),
            }
        })
        .collect()
}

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

#[cfg(test)]
mod tests {
    use super::*;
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
