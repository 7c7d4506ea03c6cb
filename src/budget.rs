//! The resource budget: before a run, sweep or study allocates anything, estimate its work,
//! memory and trace size from the scenario, and refuse what would exhaust the machine, naming
//! the keys responsible and how to raise the cap.
//!
//! Units. *Work* counts plant component-steps (one turbine, the solar farm, the battery or a
//! supervisor advanced one step ≈ 20–50 ns here): a run is `steps × supervisors × (turbines +
//! 3)`, plus each wake evaluation's `turbines²`, plus each planner solve (a dispatch LP period
//! ≈ 1 000, a mode-MILP interval with its binaries ≈ 30 000). The default cap, 2e9, is about a
//! minute of one core; a year at 1 s of the paper plant with one supervisor is 4e8, the shipped
//! `day_switching` (288 MILP re-plans) 6e8. *Memory* counts what a run holds regardless of its
//! length once streamed: the inputs window (a day, or the whole run when a planner reads to its
//! end), the figure columns of `hwb compare` (12 `f32` and the `f64` time per step and supervisor), planner models
//! and noisy-forecast paths. *Trace* counts the CSV bytes written.
//!
//! Raise a cap with `--allow-large` (the CLI; no cap at all) or the scenario's `[budget]`
//! table (`max_work`, `max_trace_bytes`).

use crate::error::{Error, ErrorKind, Result, short};
use crate::scenario::{Scenario, SupervisorEntry, WakeUpdate};

pub use crate::limits::MAX_MEMORY_BYTES;
pub use crate::limits::MAX_WORK;
/// Default cap on the trace bytes a command writes.
pub const MAX_TRACE_BYTES: f64 = 20e9;
/// Default cap on the runs of one sweep (or shard) or study.
pub const MAX_RUNS: f64 = 100_000.0;

/// Work of starting one run (its scenario applied and validated, files read, plant and
/// supervisors built): ≈ 30 ms measured on a 240-step sweep run.
const RUN_START_WORK: f64 = 1e6;
/// Work of one evaluation of the PVWatts chain (≈ 2.2 µs here).
const PV_CHAIN_WORK: f64 = 75.0;
/// Work per sample of a noisy forecast's error path, generated afresh for every issue time
/// (≈ 16 ns measured: 1e10 samples in 166 s).
const NOISE_SAMPLE_WORK: f64 = 1.0;
/// Work per sample of the synthetic wind's spline.
const WIND_SAMPLE_WORK: f64 = 2.0;
/// Work of checking one sweep point per byte of its base scenario (the base edited, parsed and
/// validated: ≈ 0.5 s for a 2.5 MB base).
pub const PROBE_BYTE_WORK: f64 = 7.0;
/// Work of starting one run, for callers that count runs before estimating them.
pub const RUN_START: f64 = RUN_START_WORK;
/// Bytes of inputs held per step: eight weather and demand columns, the pressure (when the
/// weather has it), the dynamic export limit (when the plant has one), and the plant's three
/// PV series.
const INPUT_BYTES_PER_STEP: f64 = 13.0 * 8.0;
/// Bytes of figure columns per step and supervisor (12 `f32` and the `f64` time).
const SERIES_BYTES_PER_STEP: f64 = 12.0 * 4.0 + 8.0;
/// Trace bytes per cell (a number with its comma).
const TRACE_BYTES_PER_CELL: f64 = 11.0;
/// Trace columns without the per-turbine ones.
const TRACE_BASE_COLUMNS: f64 = 70.0;

pub use crate::limits::{allow_large, set_allow_large};

/// What a command will produce besides metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Outputs {
    /// Trace CSVs written.
    pub traces: bool,
    /// Figure columns recorded (`hwb compare`).
    pub figures: bool,
    /// Traces kept in memory (the library's `TraceSink::Memory`).
    pub in_memory: bool,
}

/// One term of an estimate and the keys that set it.
#[derive(Debug, Clone)]
struct Term {
    amount: f64,
    what: String,
    keys: String,
}

/// The estimated cost of a command.
#[derive(Debug, Clone, Default)]
pub struct Estimate {
    work: Vec<Term>,
    memory: Vec<Term>,
    trace: Vec<Term>,
    /// Runs (a sweep's or a study's; 1 for a scenario run).
    pub runs: f64,
    /// The keys that set the number of runs (a sweep's axes).
    pub runs_keys: String,
    /// How to bring the number of runs down (default: shard the sweep).
    pub runs_hint: String,
}

impl Estimate {
    /// Total work, component-steps.
    pub fn work(&self) -> f64 {
        self.work.iter().map(|t| t.amount).sum()
    }
    /// Peak memory, bytes (the terms are held at once).
    pub fn memory_bytes(&self) -> f64 {
        self.memory.iter().map(|t| t.amount).sum()
    }
    /// Trace bytes written.
    pub fn trace_bytes(&self) -> f64 {
        self.trace.iter().map(|t| t.amount).sum()
    }

    /// Adds a work term (`what` it is, the `keys` that set it).
    pub fn add_work(&mut self, amount: f64, what: impl Into<String>, keys: impl Into<String>) {
        self.work.push(term(amount, what, keys));
    }

    /// This estimate repeated `k` times in sequence (work and trace add up, memory does not).
    pub fn times(mut self, k: f64, label: &str) -> Self {
        for t in self.work.iter_mut().chain(self.trace.iter_mut()) {
            t.amount *= k;
            t.what = format!("{} × {label}", t.what);
        }
        self.runs *= k;
        self
    }

    /// Adds `other` run after this one (work and trace add; memory is the larger).
    pub fn then(mut self, other: Estimate) -> Self {
        if other.memory_bytes() > self.memory_bytes() {
            self.memory = other.memory;
        }
        self.work.extend(other.work);
        self.trace.extend(other.trace);
        self.runs += other.runs;
        if self.runs_keys.is_empty() {
            self.runs_keys = other.runs_keys;
        }
        self
    }
}

/// The caps a scenario runs under: the defaults, its `[budget]` table, or none.
#[derive(Debug, Clone, Copy)]
pub struct Caps {
    /// Work, component-steps.
    pub work: f64,
    /// Memory, bytes.
    pub memory_bytes: f64,
    /// Trace bytes.
    pub trace_bytes: f64,
    /// Runs.
    pub runs: f64,
}

impl Caps {
    /// The caps of `sc` (its `[budget]` table over the defaults; none with `--allow-large`).
    pub fn of(sc: &Scenario) -> Self {
        if allow_large() {
            return Caps {
                work: f64::INFINITY,
                memory_bytes: f64::INFINITY,
                trace_bytes: f64::INFINITY,
                runs: f64::INFINITY,
            };
        }
        let b = &sc.spec.budget;
        Caps {
            work: b.max_work.unwrap_or(MAX_WORK),
            memory_bytes: MAX_MEMORY_BYTES,
            trace_bytes: b.max_trace_bytes.unwrap_or(MAX_TRACE_BYTES),
            runs: MAX_RUNS,
        }
    }
}

fn term(amount: f64, what: impl Into<String>, keys: impl Into<String>) -> Term {
    Term {
        amount,
        what: what.into(),
        keys: keys.into(),
    }
}

/// The estimate of running `entries` of `sc` once, together, with `out`.
pub fn estimate_run(sc: &Scenario, entries: &[&SupervisorEntry], out: Outputs) -> Estimate {
    let s = &sc.spec;
    let n = sc.n_steps as f64;
    let m = entries.len().max(1) as f64;
    let nt = s.wind.as_ref().map_or(0.0, |w| w.n_turbines as f64);
    let components = nt + 3.0;
    let mut e = Estimate {
        runs: 1.0,
        ..Default::default()
    };
    e.work.push(term(
        n * m * components + m * RUN_START_WORK,
        format!(
            "{} steps × {} supervisors × {} components",
            short(n),
            m,
            components
        ),
        "time.duration_s / time.dt_s, the [[supervisor]] entries, wind.n_turbines",
    ));
    if let Some(p) = &s.solar
        && p.model == crate::scenario::SolarModelKind::Pvwatts
    {
        e.work.push(term(
            n * m * PV_CHAIN_WORK,
            format!("{} evaluations of the PVWatts chain × {} runs", short(n), m),
            "time.duration_s / time.dt_s, solar.model",
        ));
    }
    if let Some(crate::scenario::WindInput::Synthetic {
        sample_period_s,
        perturbation_period_s,
        ..
    }) = &s.inputs.wind
    {
        let samples =
            s.time.duration_s / sample_period_s + s.time.duration_s / perturbation_period_s;
        e.work.push(term(
            m * samples * WIND_SAMPLE_WORK,
            format!("{} samples of the synthetic wind", short(samples)),
            "inputs.wind.synthetic.sample_period_s, time.duration_s",
        ));
    }
    if let Some(w) = &s.wind
        && w.wake.model == crate::scenario::WakeModelKind::Gauss
    {
        let evals = match w.wake.update {
            WakeUpdate::Window => (n * sc.dt_s() / w.wake.window_s).ceil(),
            // A threshold cadence may re-evaluate every step in gusty wind.
            WakeUpdate::EveryStep | WakeUpdate::Threshold => n,
        };
        e.work.push(term(
            evals * nt * nt,
            format!("{} wake evaluations × {}² turbine pairs", short(evals), nt),
            "wind.n_turbines, wind.wake.update, time.dt_s",
        ));
    }
    // What a run holds: the inputs window (a day, or the whole run when a planner reads to
    // its end), the wake factors of that window, and per planner its LP and forecast paths.
    let day_steps = (crate::scenario::STREAM_SEGMENT_S / sc.dt_s())
        .ceil()
        .min(n);
    let mut window = 2.0 * day_steps;
    let mut window_keys = "time.dt_s (a day of steps is held)".to_string();
    for (i, en) in entries.iter().enumerate() {
        let idx = s
            .supervisor
            .iter()
            .position(|x| std::ptr::eq(x, *en))
            .unwrap_or(i);
        let key = |k: &str| format!("supervisor[{idx}].{k}");
        let period_steps = sc.period_steps(en) as f64;
        // What the kind costs, by its own account (the supervisor registry).
        let c = crate::supervisor::registry::cost(en, s);
        let table = en.kind_name().to_string();
        let keys_of = |ks: &[&str]| {
            ks.iter()
                .map(|k| key(&format!("{table}.{k}")))
                .collect::<Vec<_>>()
                .join(", ")
        };
        e.work.push(term(
            n / period_steps * (c.decision_work + s.measurement_fault.len() as f64),
            format!("`{}`: {} decisions", en.name, short(n / period_steps)),
            format!("{}, time.supervisory_period_s", key(&table)),
        ));
        for sv in &c.solves {
            e.work.push(term(
                sv.count * sv.work,
                format!("`{}`: {} solves × {}", en.name, sv.count, sv.what),
                keys_of(&sv.keys),
            ));
            e.memory.push(term(
                sv.memory_bytes,
                format!("`{}`: a {}", en.name, sv.what),
                keys_of(&sv.keys),
            ));
        }
        let reads = crate::supervisor::registry::reads_forecasts(en);
        if reads {
            match c.lookahead_s {
                None if window < n => {
                    window = n;
                    window_keys = format!(
                        "{} absent: `{}` plans to the run's end, so the whole run's inputs are held",
                        key(&format!("{table}.{}", c.lookahead_key)),
                        en.name
                    );
                }
                Some(h) => window = window.max(day_steps + (h / sc.dt_s()).ceil()).min(n),
                None => {}
            }
        }
        if let (true, Some(crate::config::ForecastSpec::Noisy(p))) = (reads, &en.forecast) {
            let lead = c.lookahead_s.unwrap_or(s.time.duration_s);
            let issues = c.forecast_issues;
            e.work.push(term(
                issues * lead / p.resolution_s * NOISE_SAMPLE_WORK,
                format!(
                    "`{}`: {} forecast issues × {} error samples",
                    en.name,
                    issues,
                    short(lead / p.resolution_s)
                ),
                key("forecast.noisy.resolution_s"),
            ));
            e.memory.push(term(
                lead / p.resolution_s * 16.0,
                format!(
                    "`{}`: a noisy-forecast path of {} samples",
                    en.name,
                    short(lead / p.resolution_s)
                ),
                key("forecast.noisy.resolution_s"),
            ));
        }
    }
    e.memory.push(term(
        window * (INPUT_BYTES_PER_STEP + 8.0 * nt),
        format!("{} steps of inputs held", short(window)),
        window_keys,
    ));
    if out.figures {
        e.memory.push(term(
            n * m * SERIES_BYTES_PER_STEP,
            format!("figure columns of {} steps × {} supervisors", short(n), m),
            "time.duration_s / time.dt_s (or --no-figures)",
        ));
    }
    if out.in_memory {
        e.memory.push(term(
            n * m * (TRACE_BASE_COLUMNS + 2.0 * nt) * 8.0,
            format!("traces of {} steps × {} supervisors in memory", short(n), m),
            "time.duration_s / time.dt_s",
        ));
    }
    if out.traces {
        let per_turbine = if s.output.per_turbine { 2.0 * nt } else { 0.0 };
        e.trace.push(term(
            n * m * (TRACE_BASE_COLUMNS + per_turbine) * TRACE_BYTES_PER_CELL,
            format!("{} trace rows × {} supervisors", short(n), m),
            "time.duration_s / time.dt_s, output.per_turbine (or --no-trace)",
        ));
    }
    e
}

/// The memory of a run's whole inputs held at once (what `hwb forecast-study` builds).
pub fn whole_inputs(sc: &Scenario) -> Estimate {
    let n = sc.n_steps as f64;
    let nt = sc.spec.wind.as_ref().map_or(0.0, |w| w.n_turbines as f64);
    Estimate {
        memory: vec![term(
            n * (INPUT_BYTES_PER_STEP + 8.0 * nt),
            format!("the whole run's inputs, {} steps", short(n)),
            "time.duration_s / time.dt_s",
        )],
        ..Default::default()
    }
}

fn largest(terms: &[Term]) -> Option<&Term> {
    terms.iter().max_by(|a, b| a.amount.total_cmp(&b.amount))
}

/// Refuses `e` when it exceeds `caps`; the error names the file, the largest term and its keys,
/// and how to raise the cap.
pub fn check(e: &Estimate, caps: Caps, file: &std::path::Path) -> Result<()> {
    let raise = "raise the cap with `--allow-large`";
    let fail = |what: &str, amount: f64, cap: f64, t: Option<&Term>, how: &str| {
        let (detail, keys) = t.map_or((String::new(), String::new()), |t| {
            (format!(" (largest: {})", t.what), t.keys.clone())
        });
        let mut err = Error::new(
            ErrorKind::InvalidValue,
            format!(
                "refused before starting: {what} of {} exceeds the budget of {}{detail}; \
                 keys responsible: {keys}; {how}",
                short(amount.ceil()),
                short(cap)
            ),
        )
        .in_file(file);
        if let Some(t) = t {
            err = err.with_field(t.keys.split([',', ' ']).next().unwrap_or_default());
        }
        err
    };
    if e.runs > caps.runs {
        let keys = term(
            e.runs,
            format!("{} runs", short(e.runs)),
            e.runs_keys.clone(),
        );
        let hint = if e.runs_hint.is_empty() {
            format!("shard the sweep (--shard i/n) or {raise}")
        } else {
            format!("{} or {raise}", e.runs_hint)
        };
        return Err(fail(
            "the number of runs",
            e.runs,
            caps.runs,
            Some(&keys),
            &hint,
        ));
    }
    let w = e.work();
    if w.is_nan() || w > caps.work {
        return Err(fail(
            "the work (component-steps)",
            w,
            caps.work,
            largest(&e.work),
            &format!("{raise} or the scenario's [budget] max_work"),
        ));
    }
    let m = e.memory_bytes();
    if m.is_nan() || m > caps.memory_bytes {
        return Err(fail(
            "the memory (bytes)",
            m,
            caps.memory_bytes,
            largest(&e.memory),
            raise,
        ));
    }
    let t = e.trace_bytes();
    if t.is_nan() || t > caps.trace_bytes {
        return Err(fail(
            "the trace size (bytes)",
            t,
            caps.trace_bytes,
            largest(&e.trace),
            &format!("{raise}, the scenario's [budget] max_trace_bytes, or --no-trace"),
        ));
    }
    Ok(())
}

/// Estimates and checks running `entries` of `sc` once with `out`; a refusal names the line of
/// the responsible key in the scenario.
pub fn check_run(sc: &Scenario, entries: &[&SupervisorEntry], out: Outputs) -> Result<()> {
    check(&estimate_run(sc, entries, out), Caps::of(sc), &sc.path)
        .map_err(|e| crate::scenario::locate(e, &sc.text, &sc.path))
}

/// A data file's bytes, lines, commas and first-line columns ([`crate::data::scan_counts`]).
pub type FileCounts = (usize, usize, usize, usize);

/// Checks that redrawing from `traces` (each with its counts from [`crate::data::scan_counts`])
/// fits the memory cap: one trace parsed at a time ([`crate::data::table_bytes`]), and the
/// figure columns of every one kept (12 `f32` and the `f64` time per row).
pub fn check_replot(traces: &[(std::path::PathBuf, FileCounts)]) -> Result<()> {
    if allow_large() {
        return Ok(());
    }
    let kept: f64 = traces
        .iter()
        .map(|(_, (_, rows, _, _))| *rows as f64 * SERIES_BYTES_PER_STEP)
        .sum();
    for (path, (bytes, rows, commas, ncol)) in traces {
        let (bytes, rows, commas, ncol) = (*bytes, *rows, *commas, *ncol);
        let parse = crate::data::table_bytes(bytes, rows, commas, ncol);
        let e = Estimate {
            memory: vec![
                term(
                    parse,
                    format!("parsing {} rows", short(rows as f64)),
                    "the trace",
                ),
                term(
                    kept,
                    format!("figure columns of {} traces", traces.len()),
                    "report.json supervisors",
                ),
            ],
            ..Default::default()
        };
        check(
            &e,
            Caps {
                work: f64::INFINITY,
                memory_bytes: MAX_MEMORY_BYTES,
                trace_bytes: f64::INFINITY,
                runs: f64::INFINITY,
            },
            path,
        )?;
    }
    Ok(())
}

/// Checks that `jobs` worker threads (0 = all cores) do not exceed the machine's cores.
pub fn check_jobs(jobs: usize) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if jobs > cores {
        return Err(Error::invalid(
            "--jobs",
            format!(
                "{jobs} threads on a machine with {cores} cores; use at most {cores} (0 = all)"
            ),
        ));
    }
    Ok(if jobs == 0 { cores } else { jobs })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Scenario {
        Scenario::from_text(text, std::path::Path::new("b.toml")).unwrap()
    }

    const BASE: &str = r#"
[time]
start_utc = "2024-06-24T18:00:00Z"
duration_s = DUR
dt_s = DT
supervisory_period_s = 1

[battery]
charge_rate_kw = 100
discharge_rate_kw = 100
energy_kwh = 400
soc_initial = 0.5

[solar]
capacity_dc_kw = 1000
latitude_deg = 40
longitude_deg = -105
model = "simple"

[inputs.solar.constant]
ghi_w_m2 = 800
dni_w_m2 = 700
dhi_w_m2 = 100
air_temp_c = 25

[demand.constant]
power_kw = 1000

[[supervisor]]
name = "r"
[supervisor.rule_based]
"#;

    #[test]
    fn a_long_fine_run_is_refused_naming_its_keys() {
        let sc = load(&BASE.replace("DUR", "864000").replace("DT", "0.001"));
        let entries: Vec<&SupervisorEntry> = sc.spec.supervisor.iter().collect();
        let e = check_run(&sc, &entries, Outputs::default()).unwrap_err();
        assert!(e.message.contains("time.duration_s / time.dt_s"), "{e}");
        assert!(e.message.contains("--allow-large"), "{e}");
        let sc = load(&BASE.replace("DUR", "86400").replace("DT", "1"));
        let entries: Vec<&SupervisorEntry> = sc.spec.supervisor.iter().collect();
        check_run(
            &sc,
            &entries,
            Outputs {
                traces: true,
                figures: true,
                in_memory: false,
            },
        )
        .unwrap();
    }

    #[test]
    fn jobs_are_bounded_by_the_cores() {
        assert!(check_jobs(100_000).is_err());
        assert!(check_jobs(0).unwrap() >= 1);
    }
}
