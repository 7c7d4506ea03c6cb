//! `hwb`: the workbench's command line.

use anyhow::{Context, Result, anyhow};
use clap::{Parser, Subcommand};
use hwb::metrics::{self, Metrics};
use hwb::scenario::{self, Scenario};
use hwb::workbench::{self, RunResult};
use hwb::{Error, ErrorKind, baseline, files};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `println!` that ends the program quietly when stdout is closed (e.g. piped into `head`),
/// instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `print!` with the same behaviour.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `--trace-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TraceFormatArg {
    /// CSV (the default).
    Csv,
    /// Parquet: the same columns, typed, for pandas, polars and Arrow.
    Parquet,
}

impl From<TraceFormatArg> for workbench::TraceFormat {
    fn from(f: TraceFormatArg) -> Self {
        match f {
            TraceFormatArg::Csv => workbench::TraceFormat::Csv,
            TraceFormatArg::Parquet => workbench::TraceFormat::Parquet,
        }
    }
}

#[derive(Parser)]
#[command(
    name = "hwb",
    version,
    about = "Benchmark supervisory controllers of wind + solar + battery hybrid plants"
)]
struct Cli {
    /// Show solver (HiGHS) output.
    #[arg(long, global = true)]
    verbose: bool,
    /// Lift the resource budget (work, memory, trace size, runs) and raise the data-file cap
    /// from 256 MiB to 16 GiB.
    #[arg(long, global = true)]
    allow_large: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run supervisors of a scenario: trace + metrics under <out>/<scenario>/run/.
    Run(RunArgs),
    /// Run every supervisor of a scenario on the same inputs; table to stdout; summary, metrics,
    /// figures and traces under <out>/<scenario>/.
    Compare(CompareArgs),
    /// Redraw a report's figures and summary from its saved traces, without re-running.
    Plot(PlotArgs),
    /// List the scenarios with their one-line descriptions.
    Scenarios(ScenariosArgs),
    /// One supervisory step from a JSON observation; prints the decision (and new state) as JSON.
    Decide(DecideArgs),
    /// Write blessed metrics for scenarios into the baselines directory.
    Bless(BlessArgs),
    /// Run the scenario's planners down the forecast rungs (oracle, perfect, noisy spreads) beside
    /// its forecast-free supervisors; Markdown table to stdout, CSV under <out>/<scenario>/.
    ForecastStudy(ForecastStudyArgs),
    /// Run a Monte Carlo sweep (file format: docs/src/sweeps.md) in parallel; runs.csv, summary and
    /// figures under <out>/<name>/ (a shard: <out>/<name>/shard_<i>_of_<n>/).
    Sweep(SweepArgs),
    /// Merge shard outputs of a sweep into the same runs.csv, summary and figures as an unsharded
    /// run, under <out>/<name>/.
    SweepMerge(SweepMergeArgs),
    /// Run a benchmark (file format: docs/src/benchmarks.md): every supervisor on every test day x seed,
    /// in parallel; runs.csv, the paired report and figures under <out>/<name>/ (a shard:
    /// <out>/<name>/shard_<i>_of_<n>/).
    Benchmark(BenchmarkArgs),
    /// Merge shard outputs of a benchmark into the same files as an unsharded run.
    BenchmarkMerge(BenchmarkMergeArgs),
    /// Fit the planners' model factors on a benchmark's training days only and write them to
    /// its calibration file.
    Calibrate(CalibrateArgs),
    /// Evaluate one plant component standalone from files (formats: docs/src/models-plant.md).
    Plant(PlantArgs),
    /// Print the declared range of every numeric input (Markdown), as docs/src/ranges.md lists them.
    Ranges,
    /// Validate the downscaled irradiance out of sample on the measured days (BSRN month halves,
    /// BSRN to SRRL, SRRL leave-one-out): KS distance of 1-min ramps, index variance, and the
    /// figures under OUT/downscale/.
    DownscaleCheck(DownscaleCheckArgs),
    /// Re-run scenarios and compare against their baselines; non-zero exit on any change.
    Check(CheckArgs),
}

/// The options of `hwb run`.
#[derive(clap::Args)]
struct RunArgs {
    /// Scenario file or name (default: the built-in default scenario).
    scenario: Option<String>,
    /// Supervisor(s) to run (default: all of the scenario).
    #[arg(long = "supervisor", short = 's')]
    supervisors: Vec<String>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// Do not write traces.
    #[arg(long)]
    no_trace: bool,
    /// Trace file format.
    #[arg(long, value_enum, default_value_t = TraceFormatArg::Csv)]
    trace_format: TraceFormatArg,
}

/// The options of `hwb compare`.
#[derive(clap::Args)]
struct CompareArgs {
    /// Scenario file or name (default: the built-in default scenario).
    scenario: Option<String>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// Do not write traces (figures are still drawn; `hwb plot` then cannot redraw them).
    #[arg(long)]
    no_trace: bool,
    /// Do not draw figures.
    #[arg(long)]
    no_figures: bool,
    /// Trace file format (`hwb plot` reads either).
    #[arg(long, value_enum, default_value_t = TraceFormatArg::Csv)]
    trace_format: TraceFormatArg,
}

/// The options of `hwb plot`.
#[derive(clap::Args)]
struct PlotArgs {
    /// A report directory written by `hwb compare` (holding report.json, metrics.json, traces/).
    dir: PathBuf,
}

/// The options of `hwb scenarios`.
#[derive(clap::Args)]
struct ScenariosArgs {
    /// Directory of scenario files.
    #[arg(long, default_value = "scenarios")]
    dir: PathBuf,
}

/// The options of `hwb decide`.
#[derive(clap::Args)]
struct DecideArgs {
    /// Scenario file or name.
    scenario: String,
    /// Supervisor name.
    #[arg(long, short = 's')]
    supervisor: String,
    /// Observation JSON file (fields of `Observation`).
    #[arg(long)]
    observation: PathBuf,
    /// Prior supervisor state JSON (as printed by a previous `decide`).
    #[arg(long)]
    state: Option<PathBuf>,
}

/// The options of `hwb bless`.
#[derive(clap::Args)]
struct BlessArgs {
    /// Scenario files or names (default: every scenario in scenarios/).
    scenarios: Vec<String>,
    /// Directory of scenario files.
    #[arg(long, default_value = "scenarios")]
    dir: PathBuf,
    /// Baselines directory.
    #[arg(long, default_value = "baselines")]
    baselines: PathBuf,
}

/// The options of `hwb forecast-study`.
#[derive(clap::Args)]
struct ForecastStudyArgs {
    /// Scenario file or name.
    scenario: String,
    /// Noisy-forecast spreads at one hour of lead (fractions).
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.05, 0.15, 0.30])]
    spreads: Vec<f64>,
    /// Seeds per noisy rung.
    #[arg(long, default_value_t = 3)]
    seeds: usize,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
}

/// The options of `hwb sweep`.
#[derive(clap::Args)]
struct SweepArgs {
    /// The sweep file.
    file: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Run only shard `i/n` (0 <= i < n): the runs with id % n == i.
    #[arg(long)]
    shard: Option<String>,
    /// Write every run's trace under <out>/<name>/traces/.
    #[arg(long)]
    keep_traces: bool,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// No progress output on stderr.
    #[arg(long)]
    quiet: bool,
}

/// The options of `hwb sweep-merge`.
#[derive(clap::Args)]
struct SweepMergeArgs {
    /// The sweep file.
    file: PathBuf,
    /// Shard directories (each with runs.csv and sweep.json).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
}

/// The options of `hwb benchmark`.
#[derive(clap::Args)]
struct BenchmarkArgs {
    /// The benchmark file.
    file: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Run only shard `i/n` (0 <= i < n): the runs with id % n == i.
    #[arg(long)]
    shard: Option<String>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// No progress output on stderr.
    #[arg(long)]
    quiet: bool,
}

/// The options of `hwb benchmark-merge`.
#[derive(clap::Args)]
struct BenchmarkMergeArgs {
    /// The benchmark file.
    file: PathBuf,
    /// Shard directories (each with runs.csv and sweep.json).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
}

/// The options of `hwb calibrate`.
#[derive(clap::Args)]
struct CalibrateArgs {
    /// The benchmark file.
    file: PathBuf,
}

/// The options of `hwb plant`.
#[derive(clap::Args)]
struct PlantArgs {
    #[command(subcommand)]
    component: PlantCmd,
}

/// The options of `hwb downscale-check`.
#[derive(clap::Args)]
struct DownscaleCheckArgs {
    /// Directory of the measured files.
    #[arg(long, default_value = "scenarios/data/solar")]
    data: PathBuf,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
}

/// The options of `hwb check`.
#[derive(clap::Args)]
struct CheckArgs {
    /// Scenario files or names (default: every scenario in scenarios/).
    scenarios: Vec<String>,
    /// Directory of scenario files.
    #[arg(long, default_value = "scenarios")]
    dir: PathBuf,
    /// Baselines directory.
    #[arg(long, default_value = "baselines")]
    baselines: PathBuf,
}

#[derive(Subcommand)]
enum PlantCmd {
    /// Wind farm over a table of (speed, direction): farm, no-wake and per-turbine power.
    Wind {
        /// Wind system TOML (turbine table, rotor, hub, layout CSV, optional [wake]).
        system: PathBuf,
        /// Cases CSV: wind_speed_mps, wind_direction_deg[, turbulence_intensity, wind_shear, air_density_kg_m3].
        cases: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The PVWatts-class chain over a weather file: AC, DC, POA, AOI per row.
    Solar {
        /// PVWatts-style system TOML.
        system: PathBuf,
        /// Weather CSV: time_utc, ghi_w_m2, dni_w_m2, dhi_w_m2, tdry_c, wspd_mps.
        weather: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The battery over a sequence of requests: power, reject, SOC.
    Battery {
        /// Battery TOML (the scenario's [battery] keys).
        system: PathBuf,
        /// Requests CSV: dt_s, power_setpoint_kw (+ discharge), local_generation_kw.
        requests: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn emit(text: &str, out: Option<&Path>) -> Result<()> {
    match out {
        Some(p) => {
            files::confine_outputs_to(p.parent().unwrap_or(Path::new("."))).for_process();
            Ok(files::write_atomic(p, text.as_bytes())?)
        }
        None => {
            out!("{text}");
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    files::install_signal_cleanup();
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Resolves a scenario argument: a path, a name in `scenarios/`, or a built-in name.
fn load_scenario(arg: Option<&str>) -> Result<Scenario> {
    let Some(a) = arg else {
        return Ok(Scenario::builtin_default()?);
    };
    let p = PathBuf::from(a);
    if p.exists() || a.ends_with(".toml") {
        return Ok(Scenario::load(&p)?);
    }
    let in_dir = Path::new("scenarios").join(format!("{a}.toml"));
    if in_dir.exists() {
        return Ok(Scenario::load(&in_dir)?);
    }
    if a == scenario::DEFAULT_SCENARIO {
        return Ok(Scenario::builtin_default()?);
    }
    Err(Error::new(
        ErrorKind::UnknownName,
        format!("no scenario `{a}` (not a file, not in scenarios/; `hwb scenarios` lists them)"),
    )
    .into())
}

fn scenario_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

fn print_timing(results: &[RunResult]) {
    for r in results {
        for w in &r.outcome.warnings {
            eprintln!("warning: {w}");
        }
        outln!(
            "{}: {} steps ({} decisions) in {:.3} s wall, {:.0}x real time",
            r.supervisor,
            r.outcome.n_steps,
            r.outcome.n_decisions,
            r.outcome.wall_s,
            r.outcome.speedup
        );
    }
}

fn rows(results: &[RunResult]) -> Vec<(String, Metrics)> {
    results
        .iter()
        .map(|r| (r.supervisor.clone(), r.metrics.clone()))
        .collect()
}

/// Checks a command-line number against its declared range ([`hwb::limits::CLI`]).
fn cli_range(option: &str, v: f64) -> Result<()> {
    hwb::limits::cli(option).check(option, v)?;
    Ok(())
}

/// `out/<name>/<more...>`, each part a plain component and no symbolic link on the way; every
/// later write of the process is confined to `out`.
fn out_dir(out: &Path, parts: &[&str]) -> Result<PathBuf> {
    files::confine_outputs_to(out).for_process();
    Ok(files::under(out, parts)?)
}

/// A sweep's or benchmark's `--jobs` (checked) and `--shard i/n` (parsed).
fn jobs_and_shard(jobs: usize, shard: Option<&str>) -> Result<(usize, Option<(usize, usize)>)> {
    cli_range("--jobs", jobs as f64)?;
    let jobs = hwb::budget::check_jobs(jobs)?;
    let shard = shard.map(hwb::sweep::parse_shard).transpose()?;
    Ok((jobs, shard))
}

/// The output directory of a sweep or benchmark `name` under `out`: its shard's own when
/// sharded.
fn shard_dir(out: &Path, name: &str, shard: Option<(usize, usize)>) -> Result<PathBuf> {
    match shard {
        Some((i, n)) => out_dir(out, &[name, &format!("shard_{i}_of_{n}")]),
        None => out_dir(out, &[name]),
    }
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    hwb::supervisor::dispatch::lp::set_verbose(cli.verbose);
    hwb::budget::set_allow_large(cli.allow_large);
    // `run`, `compare` and `check` of more than a few simulated days show their progress.
    hwb::progress::set_run_progress(matches!(
        cli.cmd,
        Cmd::Run(_) | Cmd::Compare(_) | Cmd::Check(_)
    ));
    match cli.cmd {
        Cmd::Run(a) => cmd_run(a),
        Cmd::Compare(a) => cmd_compare(a),
        Cmd::Sweep(a) => cmd_sweep(a),
        Cmd::Benchmark(a) => cmd_benchmark(a),
        Cmd::BenchmarkMerge(a) => cmd_benchmark_merge(a),
        Cmd::Calibrate(a) => cmd_calibrate(a),
        Cmd::SweepMerge(a) => cmd_sweep_merge(a),
        Cmd::Plot(a) => cmd_plot(a),
        Cmd::Scenarios(a) => cmd_scenarios(a),
        Cmd::Decide(a) => cmd_decide(a),
        Cmd::Bless(a) => cmd_bless(a),
        Cmd::ForecastStudy(a) => cmd_forecast_study(a),
        Cmd::Plant(a) => cmd_plant(a),
        Cmd::Ranges => cmd_ranges(),
        Cmd::DownscaleCheck(a) => cmd_downscale_check(a),
        Cmd::Check(a) => cmd_check(a),
    }
}

/// `hwb run`.
fn cmd_run(
    RunArgs {
        scenario,
        supervisors,
        out,
        no_trace,
        trace_format,
    }: RunArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let sc = load_scenario(scenario.as_deref())?;
    let dir = out_dir(&out, &[&sc.name, "run"])?;
    let trace_dir = (!no_trace).then(|| dir.join("traces"));
    let results = workbench::run_many_as(
        &sc,
        &supervisors,
        trace_dir.as_deref(),
        trace_format.into(),
        false,
        false,
    )?;
    workbench::write_metrics(&dir, &sc, &results)?;
    out!("{}", metrics::format_table(&rows(&results)));
    print_timing(&results);
    if workbench::streams_inputs(&sc) {
        outln!(
            "inputs streamed {} s of simulated time at a time, supervisors in lockstep",
            workbench::STREAM_SEGMENT_S
        );
    }
    let sim_s = sc.spec.time.duration_s * results.len() as f64;
    let wall = t.elapsed().as_secs_f64();
    outln!(
        "wrote {}; total {:.3} s wall for {:.0} s simulated per supervisor ({:.0}x real time overall)",
        dir.display(),
        wall,
        sc.spec.time.duration_s,
        sim_s / wall
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb compare`.
fn cmd_compare(
    CompareArgs {
        scenario,
        out,
        no_trace,
        no_figures,
        trace_format,
    }: CompareArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let arg = scenario.clone();
    let sc = load_scenario(arg.as_deref())?;
    let dir = out_dir(&out, &[&sc.name])?;
    let command = match &scenario {
        Some(s) => format!("hwb compare {s}"),
        None => "hwb compare".to_string(),
    };
    let workbench::Comparison {
        results,
        figures: figs,
        draw_s,
    } = workbench::compare_as(
        &sc,
        &dir,
        no_trace,
        no_figures,
        &command,
        trace_format.into(),
    )?;
    out!("{}", metrics::format_table(&rows(&results)));
    print_timing(&results);
    if let Some(d) = draw_s {
        outln!("drew {} figures in {:.3} s wall", figs.len(), d);
    }
    let wall = t.elapsed().as_secs_f64();
    outln!(
        "wrote {}; total {:.3} s wall ({:.0}x real time over {} supervisors)",
        dir.display(),
        wall,
        sc.spec.time.duration_s * results.len() as f64 / wall,
        results.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb sweep`.
fn cmd_sweep(
    SweepArgs {
        file,
        jobs,
        shard,
        keep_traces,
        out,
        quiet,
    }: SweepArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let (jobs, shard) = jobs_and_shard(jobs, shard.as_deref())?;
    let sweep = hwb::sweep::Sweep::load_shard(&file, shard)?;
    let dir = shard_dir(&out, &sweep.name, shard)?;
    let traces = keep_traces.then(|| dir.join("traces"));
    if let Some(d) = &traces {
        std::fs::create_dir_all(d).map_err(|e| hwb::Error::io(d, &e))?;
    }
    let opt = hwb::sweep::SweepOptions {
        jobs,
        shard,
        keep_traces: traces,
        progress: !quiet,
    };
    let results = hwb::sweep::execute(&sweep, &opt)?;
    let run_s = t.elapsed().as_secs_f64();
    let lines = hwb::sweep::summary::rows_text(&sweep, &results);
    hwb::sweep::write_outputs(&dir, &sweep, &lines, shard)?;
    if shard.is_none() {
        out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    }
    let threads = jobs;
    outln!(
        "sweep {}: {} of {} runs on {threads} threads in {run_s:.2} s ({:.1} runs/s); total {:.2} s; wrote {}",
        sweep.name,
        results.len(),
        sweep.total_runs,
        results.len() as f64 / run_s.max(1e-9),
        t.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb benchmark`.
fn cmd_benchmark(
    BenchmarkArgs {
        file,
        jobs,
        shard,
        out,
        quiet,
    }: BenchmarkArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let (jobs, shard) = jobs_and_shard(jobs, shard.as_deref())?;
    let bench = hwb::benchmark::Benchmark::load(&file, shard)?;
    let dir = shard_dir(&out, &bench.name, shard)?;
    let opt = hwb::sweep::SweepOptions {
        jobs,
        shard,
        keep_traces: None,
        progress: !quiet,
    };
    let results = hwb::sweep::execute(&bench.sweep, &opt)?;
    let run_s = t.elapsed().as_secs_f64();
    let lines = hwb::sweep::summary::rows_text(&bench.sweep, &results);
    hwb::benchmark::write_outputs(&dir, &bench, &lines, shard)?;
    if shard.is_none() {
        out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    }
    outln!(
        "benchmark {}: {} of {} runs ({} test days) on {jobs} threads in {run_s:.2} s ({:.1} runs/s); total {:.2} s; wrote {}",
        bench.name,
        results.len(),
        bench.sweep.total_runs,
        bench.test.len(),
        results.len() as f64 / run_s.max(1e-9),
        t.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb benchmark-merge`.
fn cmd_benchmark_merge(
    BenchmarkMergeArgs { file, shards, out }: BenchmarkMergeArgs,
) -> Result<ExitCode> {
    let bench = hwb::benchmark::Benchmark::load(&file, None)?;
    let dir = out_dir(&out, &[&bench.name])?;
    hwb::benchmark::merge(&dir, &bench, &shards)?;
    out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    outln!(
        "merged {} shards ({} runs) into {}",
        shards.len(),
        bench.sweep.total_runs,
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb calibrate`.
fn cmd_calibrate(CalibrateArgs { file }: CalibrateArgs) -> Result<ExitCode> {
    let t = Instant::now();
    let (path, c) = hwb::benchmark::calibrate::calibrate(&file)?;
    for (k, v) in &c.factors {
        let ev = c.evidence.get(k).copied().unwrap_or([f64::NAN; 2]);
        outln!(
            "{k} = {v:.4} (measured {:.1} MWh, model at 1 {:.1} MWh)",
            ev[0],
            ev[1]
        );
    }
    outln!(
        "fitted on {} training days in {:.2} s; wrote {}",
        c.fitted_on.len(),
        t.elapsed().as_secs_f64(),
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb sweep-merge`.
fn cmd_sweep_merge(SweepMergeArgs { file, shards, out }: SweepMergeArgs) -> Result<ExitCode> {
    let sweep = hwb::sweep::Sweep::load(&file)?;
    let dir = out_dir(&out, &[&sweep.name])?;
    hwb::sweep::merge(&dir, &sweep, &shards)?;
    out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    outln!(
        "merged {} shards ({} runs) into {}",
        shards.len(),
        sweep.total_runs,
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb plot`.
fn cmd_plot(PlotArgs { dir }: PlotArgs) -> Result<ExitCode> {
    files::confine_outputs_to(&dir).for_process();
    let (figs, wall) = hwb::report::replot(&dir)?;
    outln!(
        "drew {} figures in {:.3} s wall; wrote {}",
        figs.len(),
        wall,
        dir.join("summary.md").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb scenarios`.
fn cmd_scenarios(ScenariosArgs { dir }: ScenariosArgs) -> Result<ExitCode> {
    let mut listed = false;
    if dir.is_dir() {
        for p in scenario_files(&dir)? {
            match Scenario::load(&p) {
                Ok(sc) => outln!("{:<24} {}", sc.name, sc.spec.description),
                Err(e) => outln!("{:<24} (invalid: {e})", p.display()),
            }
            listed = true;
        }
    }
    if !listed {
        let sc = Scenario::builtin_default()?;
        outln!("{:<24} {} (built in)", sc.name, sc.spec.description);
    }
    Ok(ExitCode::SUCCESS)
}

/// `hwb decide`.
fn cmd_decide(
    DecideArgs {
        scenario,
        supervisor,
        observation,
        state,
    }: DecideArgs,
) -> Result<ExitCode> {
    let sc = load_scenario(Some(&scenario))?;
    sc.supervisor(&supervisor)?;
    let obs_text = files::read_document(&observation)?;
    let obs = workbench::parse_observation(&sc, &obs_text).map_err(|e| e.in_file(&observation))?;
    let state = match state {
        Some(p) => {
            let t = files::read_document(&p)?;
            let v = workbench::parse_state(&sc, &supervisor, &t).map_err(|e| e.in_file(&p))?;
            Some((p, v))
        }
        None => None,
    };
    let out = hwb::workbench::decide(&sc, &supervisor, &obs, state.as_ref().map(|s| &s.1))
        .map_err(|e| match &state {
            // A state the supervisor refuses is the state file's fault.
            Some((p, _)) if e.field.as_deref().is_some_and(|f| f.starts_with("state")) => {
                e.in_file(p)
            }
            // A missing reference is the observation's.
            _ if e.field.as_deref() == Some("demand_kw") => e.in_file(&observation),
            _ => e,
        })?;
    outln!("{}", serde_json::to_string_pretty(&out)?);
    Ok(ExitCode::SUCCESS)
}

/// `hwb bless`.
fn cmd_bless(
    BlessArgs {
        scenarios,
        dir,
        baselines,
    }: BlessArgs,
) -> Result<ExitCode> {
    for sc in selected(&scenarios, &dir)? {
        let results = workbench::run_many(&sc, &[], None, false, false)?;
        let b = baseline::make(&sc, &rows(&results))?;
        let path = out_dir(&baselines, &[&format!("{}.json", sc.name)])?;
        baseline::write(&path, &b)?;
        outln!(
            "blessed {} ({} supervisors) -> {}",
            sc.name,
            results.len(),
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `hwb forecast-study`.
fn cmd_forecast_study(
    ForecastStudyArgs {
        scenario,
        spreads,
        seeds,
        out,
    }: ForecastStudyArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    cli_range("--seeds", seeds as f64)?;
    for s in &spreads {
        cli_range("--spreads", *s)?;
    }
    let sc = load_scenario(Some(&scenario))?;
    let rows = workbench::forecast_study(&sc, &spreads, seeds)?;
    let md = workbench::study_markdown(&rows);
    out!("{md}");
    let csv = workbench::study_csv(&rows);
    let dir = out_dir(&out, &[&sc.name])?;
    files::write_atomic(&dir.join("forecast_study.csv"), csv.as_bytes())?;
    files::write_atomic(&dir.join("forecast_study.md"), md.as_bytes())?;
    outln!(
        "wrote {}/forecast_study.{{csv,md}} in {:.1} s",
        dir.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb plant`.
fn cmd_plant(PlantArgs { component }: PlantArgs) -> Result<ExitCode> {
    use hwb::plant::standalone as sa;
    let t = Instant::now();
    let (text, out, n) = match component {
        PlantCmd::Wind { system, cases, out } => {
            let r = sa::wind(&system, &cases)?;
            (sa::wind_csv(&r), out, r.len())
        }
        PlantCmd::Solar {
            system,
            weather,
            out,
        } => {
            let r = sa::solar(&system, &weather)?;
            (sa::solar_csv(&r), out, r.len())
        }
        PlantCmd::Battery {
            system,
            requests,
            out,
        } => {
            let r = sa::battery(&system, &requests)?;
            (sa::battery_csv(&r), out, r.len())
        }
    };
    emit(&text, out.as_deref())?;
    eprintln!(
        "{n} rows evaluated in {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb ranges`.
fn cmd_ranges() -> Result<ExitCode> {
    out!("{}", hwb::scenario::ranges_markdown());
    Ok(ExitCode::SUCCESS)
}

/// `hwb downscale-check`.
fn cmd_downscale_check(DownscaleCheckArgs { data, out }: DownscaleCheckArgs) -> Result<ExitCode> {
    let dir = out_dir(&out, &["downscale"])?;
    let checks = hwb::downscale::fit::checks(&data, 1.0, 5)?;
    let mut rows = Vec::new();
    for c in &checks {
        let v = &c.validation;
        outln!(
            "fitted on {} -> tested on {}: KS of 1-min ramps {:.3} ({} measured, {} generated), index variance measured {:.4} generated {:.4}; fitted on {:?} windows (clear, broken, overcast)",
            c.fitted_on,
            c.tested_on,
            v.ks_1min,
            v.measured_ramps.len(),
            v.generated_ramps.len(),
            v.measured_index_var,
            v.generated_index_var,
            c.fit.windows
        );
        rows.push(serde_json::json!({
            "fitted_on": c.fitted_on,
            "tested_on": c.tested_on,
            "ks_1min_ramps": v.ks_1min,
            "measured_index_variance": v.measured_index_var,
            "generated_index_variance": v.generated_index_var,
            "fitted_windows": c.fit.windows,
            "fitted_params": c.fit.params,
        }));
    }
    let vals: Vec<_> = checks.iter().map(|c| c.validation.clone()).collect();
    let a = hwb::report::figures::ramp_validation(&dir.join("ramps_1min.png"), &vals)?;
    // The day figure: the SRRL 2024 afternoon generated by the fit on the BSRN month.
    let day = checks
        .iter()
        .find(|c| c.tested_on.starts_with("SRRL") && c.fitted_on.starts_with("BSRN"))
        .map_or(&vals[0], |c| &c.validation);
    let b = hwb::report::figures::downscaled_day(&dir.join("day.png"), day)?;
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "generated_at_dt_s": 1.0,
        "seeds": 5,
        "checks": rows
    }))
    .map_err(|e| hwb::Error::internal(e.to_string()))?;
    files::write_atomic(&dir.join("validation.json"), json.as_bytes())?;
    outln!(
        "wrote {}, {}, {}",
        a.display(),
        b.display(),
        dir.join("validation.json").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb check`.
fn cmd_check(
    CheckArgs {
        scenarios,
        dir,
        baselines,
    }: CheckArgs,
) -> Result<ExitCode> {
    let mut failed = false;
    for sc in selected(&scenarios, &dir)? {
        let path = out_dir(&baselines, &[&format!("{}.json", sc.name)])?;
        let old = baseline::read(&path)?;
        let results = workbench::run_many(&sc, &[], None, false, false)?;
        let new = baseline::make(&sc, &rows(&results))?;
        let mism = baseline::compare(&old, &new);
        if old.scenario_hash != new.scenario_hash {
            outln!(
                "{}: scenario or data changed since blessing (hash {} -> {})",
                sc.name,
                old.scenario_hash,
                new.scenario_hash
            );
            failed = true;
        }
        if mism.is_empty() {
            outln!(
                "{}: {} supervisors match {}",
                sc.name,
                results.len(),
                path.display()
            );
        } else {
            failed = true;
            for m in mism {
                outln!("{}: {m}", sc.name);
            }
        }
    }
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

fn selected(names: &[String], dir: &Path) -> Result<Vec<Scenario>> {
    if names.is_empty() {
        let files = scenario_files(dir)?;
        if files.is_empty() {
            return Err(anyhow!("no scenarios in {}", dir.display()));
        }
        files.iter().map(|p| Ok(Scenario::load(p)?)).collect()
    } else {
        names.iter().map(|n| load_scenario(Some(n))).collect()
    }
}
