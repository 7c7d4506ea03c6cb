//! The command line's options: one `Args` struct per command (clap derives the parser).

use clap::{Parser, Subcommand};
use hwb::workbench;
use std::path::PathBuf;

/// `--trace-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum TraceFormatArg {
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
pub(crate) struct Cli {
    /// Show solver (HiGHS) output.
    #[arg(long, global = true)]
    pub(crate) verbose: bool,
    /// Lift the resource budget (work, memory, trace size, runs) and raise the data-file cap
    /// from 256 MiB to 16 GiB.
    #[arg(long, global = true)]
    pub(crate) allow_large: bool,
    #[command(subcommand)]
    pub(crate) cmd: Cmd,
}

#[derive(Subcommand)]
pub(crate) enum Cmd {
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
pub(crate) struct RunArgs {
    /// Scenario file or name (default: the built-in default scenario).
    pub(crate) scenario: Option<String>,
    /// Supervisor(s) to run (default: all of the scenario).
    #[arg(long = "supervisor", short = 's')]
    pub(crate) supervisors: Vec<String>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
    /// Do not write traces.
    #[arg(long)]
    pub(crate) no_trace: bool,
    /// Trace file format.
    #[arg(long, value_enum, default_value_t = TraceFormatArg::Csv)]
    pub(crate) trace_format: TraceFormatArg,
}

/// The options of `hwb compare`.
#[derive(clap::Args)]
pub(crate) struct CompareArgs {
    /// Scenario file or name (default: the built-in default scenario).
    pub(crate) scenario: Option<String>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
    /// Do not write traces (figures are still drawn; `hwb plot` then cannot redraw them).
    #[arg(long)]
    pub(crate) no_trace: bool,
    /// Do not draw figures.
    #[arg(long)]
    pub(crate) no_figures: bool,
    /// Trace file format (`hwb plot` reads either).
    #[arg(long, value_enum, default_value_t = TraceFormatArg::Csv)]
    pub(crate) trace_format: TraceFormatArg,
}

/// The options of `hwb plot`.
#[derive(clap::Args)]
pub(crate) struct PlotArgs {
    /// A report directory written by `hwb compare` (holding report.json, metrics.json, traces/).
    pub(crate) dir: PathBuf,
}

/// The options of `hwb scenarios`.
#[derive(clap::Args)]
pub(crate) struct ScenariosArgs {
    /// Directory of scenario files.
    #[arg(long, default_value = "scenarios")]
    pub(crate) dir: PathBuf,
}

/// The options of `hwb decide`.
#[derive(clap::Args)]
pub(crate) struct DecideArgs {
    /// Scenario file or name.
    pub(crate) scenario: String,
    /// Supervisor name.
    #[arg(long, short = 's')]
    pub(crate) supervisor: String,
    /// Observation JSON file (fields of `Observation`).
    #[arg(long)]
    pub(crate) observation: PathBuf,
    /// Prior supervisor state JSON (as printed by a previous `decide`).
    #[arg(long)]
    pub(crate) state: Option<PathBuf>,
}

/// The options of `hwb bless`.
#[derive(clap::Args)]
pub(crate) struct BlessArgs {
    /// Scenario files or names (default: every scenario in scenarios/).
    pub(crate) scenarios: Vec<String>,
    /// Directory of scenario files.
    #[arg(long, default_value = "scenarios")]
    pub(crate) dir: PathBuf,
    /// Baselines directory.
    #[arg(long, default_value = "baselines")]
    pub(crate) baselines: PathBuf,
}

/// The options of `hwb forecast-study`.
#[derive(clap::Args)]
pub(crate) struct ForecastStudyArgs {
    /// Scenario file or name.
    pub(crate) scenario: String,
    /// Noisy-forecast spreads at one hour of lead (fractions).
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.05, 0.15, 0.30])]
    pub(crate) spreads: Vec<f64>,
    /// Seeds per noisy rung.
    #[arg(long, default_value_t = 3)]
    pub(crate) seeds: usize,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
}

/// The options of `hwb sweep`.
#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// The sweep file.
    pub(crate) file: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    pub(crate) jobs: usize,
    /// Run only shard `i/n` (0 <= i < n): the runs with id % n == i.
    #[arg(long)]
    pub(crate) shard: Option<String>,
    /// Write every run's trace under <out>/<name>/traces/.
    #[arg(long)]
    pub(crate) keep_traces: bool,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
    /// No progress output on stderr.
    #[arg(long)]
    pub(crate) quiet: bool,
}

/// The options of `hwb sweep-merge`.
#[derive(clap::Args)]
pub(crate) struct SweepMergeArgs {
    /// The sweep file.
    pub(crate) file: PathBuf,
    /// Shard directories (each with runs.csv and sweep.json).
    #[arg(required = true)]
    pub(crate) shards: Vec<PathBuf>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
}

/// The options of `hwb benchmark`.
#[derive(clap::Args)]
pub(crate) struct BenchmarkArgs {
    /// The benchmark file.
    pub(crate) file: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    pub(crate) jobs: usize,
    /// Run only shard `i/n` (0 <= i < n): the runs with id % n == i.
    #[arg(long)]
    pub(crate) shard: Option<String>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
    /// No progress output on stderr.
    #[arg(long)]
    pub(crate) quiet: bool,
}

/// The options of `hwb benchmark-merge`.
#[derive(clap::Args)]
pub(crate) struct BenchmarkMergeArgs {
    /// The benchmark file.
    pub(crate) file: PathBuf,
    /// Shard directories (each with runs.csv and sweep.json).
    #[arg(required = true)]
    pub(crate) shards: Vec<PathBuf>,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
}

/// The options of `hwb calibrate`.
#[derive(clap::Args)]
pub(crate) struct CalibrateArgs {
    /// The benchmark file.
    pub(crate) file: PathBuf,
}

/// The options of `hwb plant`.
#[derive(clap::Args)]
pub(crate) struct PlantArgs {
    #[command(subcommand)]
    pub(crate) component: PlantCmd,
}

/// The options of `hwb downscale-check`.
#[derive(clap::Args)]
pub(crate) struct DownscaleCheckArgs {
    /// Directory of the measured files.
    #[arg(long, default_value = "scenarios/data/solar")]
    pub(crate) data: PathBuf,
    /// Output root directory.
    #[arg(long, default_value = "reports")]
    pub(crate) out: PathBuf,
}

/// The options of `hwb check`.
#[derive(clap::Args)]
pub(crate) struct CheckArgs {
    /// Scenario files or names (default: every scenario in scenarios/).
    pub(crate) scenarios: Vec<String>,
    /// Directory of scenario files.
    #[arg(long, default_value = "scenarios")]
    pub(crate) dir: PathBuf,
    /// Baselines directory.
    #[arg(long, default_value = "baselines")]
    pub(crate) baselines: PathBuf,
}

#[derive(Subcommand)]
pub(crate) enum PlantCmd {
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
