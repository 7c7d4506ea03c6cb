//! The lockstep engine: every supervisor of a run advanced window by window on the same
//! streamed inputs, each with its sinks (metrics, trace, figure series).

use super::commit::{Commit, Gate, PendingTraces};
use super::{Builder, RunResult, TraceSink};
use crate::error::{Error, Result};
use crate::forecast::ForecastBuilder;
use crate::metrics::MetricsAccumulator;
use crate::plant::{PlantSeries, PlantTables, SeriesStream};
use crate::scenario::{Inputs, Scenario, SupervisorEntry};
use crate::sim::{self, CsvTraceWriter, Observer, TraceBuffer};
use crate::supervisor;
use std::path::Path;

/// Places an error raised while building or running `entry` of `sc` (a supervisor's own
/// checks at reset, say) in the scenario: its file, the entry's key and that key's line.
pub(super) fn locate_entry(e: Error, sc: &Scenario, entry: &SupervisorEntry) -> Error {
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
    let line = crate::scenario::line_of_key(&sc.text, &field);
    e.field = Some(field);
    let e = e.in_file(&sc.path);
    match line {
        Some(l) => e.at_line(l),
        None => e,
    }
}

/// A supervisor entry's run: built and waiting for its first window, then in progress.
pub(super) struct LiveRun<'e> {
    pub(super) entry: &'e SupervisorEntry,
    pub(super) forecasts: ForecastBuilder,
    pub(super) phase: Option<Phase>,
    /// Wall time per step of its last advance, s: how [`advance_all`] orders the runs.
    pub(super) step_s: Option<f64>,
    /// Its trace file being finished, once the run has taken its last step.
    pub(super) commit: Option<Commit>,
    /// Whether its group's trace files go into place.
    pub(super) gate: std::sync::Arc<Gate>,
}

/// Where a [`LiveRun`] is.
pub(super) enum Phase {
    /// Built, not started (its supervisor and sinks wait for the first window).
    Ready(Box<dyn supervisor::Supervisor>, Box<Sinks>),
    /// Started: the stepper owns them.
    Running(Box<sim::Stepper<'static, Sinks>>),
}

/// The writer of a trace file: Parquet for a `.parquet` path, CSV otherwise.
pub(super) fn trace_writer(path: &Path, per_turbine: bool) -> Box<dyn sim::FileObserver> {
    if path.extension().is_some_and(|e| e == "parquet") {
        Box::new(sim::parquet::ParquetTraceWriter::new(path, per_turbine))
    } else {
        Box::new(CsvTraceWriter::new(path, per_turbine))
    }
}

/// What a run's rows go to.
pub(super) struct Sinks {
    pub(super) acc: MetricsAccumulator,
    pub(super) buf: TraceBuffer,
    pub(super) keep: bool,
    pub(super) writer: Option<Box<dyn sim::FileObserver>>,
    pub(super) rec: Option<crate::report::SeriesRecorder>,
}

impl Sinks {
    /// Every sink in use, in a fixed order (the trace writer only when `writer`).
    pub(super) fn each(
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
    pub(super) fn new(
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
    pub(super) fn lookahead_s(&self) -> Option<f64> {
        match &self.phase {
            Some(Phase::Ready(sup, _)) => sup.lookahead_s(),
            _ => None,
        }
    }

    /// Simulates up to step `upto` on the window `inputs` (starting the run at its first call:
    /// the plant is built and the supervisor reset on the first window).
    pub(super) fn advance(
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

    pub(super) fn started(&self) -> bool {
        matches!(self.phase, Some(Phase::Running(_)))
    }

    /// Whether the run has taken its last step.
    pub(super) fn is_done(&self) -> bool {
        matches!(&self.phase, Some(Phase::Running(s)) if s.is_done())
    }

    /// Hands the trace file's finish to its own thread once the run has taken its last step
    /// (the CSV blocks still to format, the fsync): it then waits on the disk while the other
    /// runs of the group still compute, where it used to start only after the last of them.
    /// The file goes into place only when the group's gate opens.
    pub(super) fn start_commit(&mut self) -> Result<()> {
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
    pub(super) fn finish(mut self) -> Result<(RunResult, Option<Commit>)> {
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
pub(super) fn segment_steps(sc: &Scenario) -> usize {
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
pub(super) fn ahead_steps(sc: &Scenario, entry: &SupervisorEntry, look: Option<f64>) -> usize {
    match look {
        Some(s) => crate::num::floor_index((s / sc.dt_s()).ceil(), sc.n_steps)
            .saturating_add(2 * sc.period_steps(entry) + 2),
        None => sc.n_steps,
    }
}

/// An error when supervisor `name` read the forecast outside the window `x` (its look-ahead
/// is too short): planning on clamped values would be silently wrong.
pub(super) fn check_misses(x: &Inputs, name: &str) -> Result<()> {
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
pub(super) fn run_entries_pending(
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
pub(super) fn advance_all(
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
