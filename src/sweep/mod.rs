//! Monte Carlo sweeps: a sweep file names a base scenario, the supervisors to run and the axes
//! to vary (seeds of the resource, the forecast error and the demand; the forecast spread;
//! supervisor parameters). `hwb sweep` expands it into runs, executes them in parallel (rayon),
//! and writes one metrics row per run, a summary (mean, median, p5, p95 per supervisor and axis
//! value) and box plots / heat maps. Results do not depend on the number of jobs, and
//! `--shard i/n` + `hwb sweep-merge` reproduce an unsharded sweep exactly.
//!
//! Axis semantics:
//! - `seed`: the scenario's master seed (`[time] seed`): every random input draws from it — the
//!   synthetic wind's perturbations, the REG-A-like demand, and the noisy forecast's errors.
//! - `demand_seed`: `seed_offset` of a `[demand.rega]` demand (another signal, all else equal).
//! - `forecast_seed`, `forecast_spread`: planners (dispatch and `fo_switching`) get a noisy
//!   forecast with this `seed_offset` and spread at one hour (the other noise parameters at their
//!   defaults); supervisors without forecasts are run once per remaining axis value, not once per
//!   forecast value.
//! - `[[axes.param]]`: a value grid for one key of one supervisor's table (dotted path relative
//!   to its `[[supervisor]]` entry, e.g. `fo.qr`); only that supervisor's runs expand over it.

mod execute;
pub mod figures;
mod load;
pub mod summary;
pub use execute::{RunResult, SweepOptions, execute, parse_shard};

use crate::error::{Error, ErrorKind, Result};
use crate::metrics::Metrics;
use crate::scenario::{Scenario, build_inputs};
use crate::workbench::{self, TraceSink};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A list of seeds: `[1, 2, 3]` or `{ from = 1, to = 50 }` (inclusive).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum SeedList {
    /// Explicit values.
    List(Vec<u64>),
    /// An inclusive range.
    Range {
        /// First seed.
        from: u64,
        /// Last seed.
        to: u64,
    },
}

impl SeedList {
    /// How many seeds, without listing them (a range up to 2^53 is refused by its count, not
    /// by an allocation).
    fn count(&self) -> f64 {
        match self {
            SeedList::List(v) => v.len() as f64,
            SeedList::Range { from, to } if to >= from => (*to - *from) as f64 + 1.0,
            SeedList::Range { .. } => 0.0,
        }
    }

    /// The `k`-th seed (below [`Self::count`]).
    fn nth(&self, k: usize) -> u64 {
        match self {
            SeedList::List(v) => v.get(k).copied().unwrap_or_default(),
            SeedList::Range { from, .. } => {
                from.saturating_add(u64::try_from(k).unwrap_or(u64::MAX))
            }
        }
    }
}

/// Days: one item or a list, each a day `2017-06-21`, a range `2017-06-01..2017-06-30` or a
/// year `2017` ([`crate::time::expand_days`]).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum DayList {
    /// One item.
    One(String),
    /// Several.
    Many(Vec<String>),
}

impl DayList {
    /// The items.
    pub fn items(&self) -> Vec<String> {
        match self {
            DayList::One(s) => vec![s.clone()],
            DayList::Many(v) => v.clone(),
        }
    }

    /// The days, in order; errors name `field[i]`.
    pub fn expand(&self, field: &str) -> Result<Vec<String>> {
        let items = self.items();
        crate::time::expand_days(&items)
            .map(|d| d.iter().map(ToString::to_string).collect())
            .map_err(|(i, m)| {
                let f = match self {
                    DayList::One(_) => field.to_string(),
                    DayList::Many(_) => format!("{field}[{i}]"),
                };
                Error::invalid(&f, m)
            })
    }
}

/// A parameter grid axis.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParamAxis {
    /// The supervisor (scenario entry name) whose key varies.
    pub supervisor: String,
    /// Dotted key inside the entry, e.g. `fo.qr`.
    pub key: String,
    /// Values.
    pub values: Vec<f64>,
}

/// The axes of a sweep.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// Days of the weather (each run starts on its day at the base's UTC time of day and lasts
    /// the base's duration; default: the base's own start).
    pub day: Option<DayList>,
    /// Master seeds (default: the scenario's own).
    pub seed: Option<SeedList>,
    /// Demand `seed_offset`s.
    pub demand_seed: Option<SeedList>,
    /// Noisy-forecast `seed_offset`s for planners.
    pub forecast_seed: Option<SeedList>,
    /// Noisy-forecast spreads at 1 h for planners.
    pub forecast_spread: Option<Vec<f64>>,
    /// Parameter grids.
    #[serde(default)]
    pub param: Vec<ParamAxis>,
}

/// A sweep file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name (default: the file stem); outputs go to `<out>/<name>/`.
    pub name: Option<String>,
    /// The base scenario, relative to the sweep file.
    pub base: PathBuf,
    /// Supervisors (scenario entry names) to run; default all.
    #[serde(default)]
    pub supervisors: Vec<String>,
    /// The axes.
    #[serde(default)]
    pub axes: Axes,
    /// The weather year of each day's year (`"2017" = "file.csv"`, relative to the sweep
    /// file): a day's run reads its `[inputs.*.nsrdb_year]` from its year's file.
    #[serde(default)]
    pub weather: std::collections::BTreeMap<String, PathBuf>,
    /// Model factors set in every supervisor whose kind has them (`wind_efficiency`,
    /// `solar_derate`: what a planner multiplies its forecast-to-power models by), e.g. from
    /// `hwb calibrate`.
    #[serde(default)]
    pub model_factors: std::collections::BTreeMap<String, f64>,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSpec {
    /// Index in the expansion (the deterministic order of the output).
    pub id: usize,
    /// Supervisor.
    pub supervisor: String,
    /// The day (`YYYY-MM-DD`; `None`: the base's start).
    pub day: Option<String>,
    /// Master seed.
    pub seed: u64,
    /// Demand seed offset (`None`: the scenario's).
    pub demand_seed: Option<u64>,
    /// Forecast seed offset (`None`: no noisy forecast imposed).
    pub forecast_seed: Option<u64>,
    /// Forecast spread (`None`: none imposed).
    pub forecast_spread: Option<f64>,
    /// Parameter values, `(key, value)`.
    pub params: Vec<(String, f64)>,
}

/// A loaded sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Name.
    pub name: String,
    /// The sweep file.
    pub path: PathBuf,
    /// Its spec.
    pub spec: SweepSpec,
    /// The base scenario's text and path.
    pub base_text: String,
    /// The weather files by year, resolved against the sweep file.
    pub weather: std::collections::BTreeMap<String, PathBuf>,
    /// The base scenario file.
    pub base_path: PathBuf,
    /// The base scenario as loaded.
    pub base: Scenario,
    /// The runs, in order (a shard's only, when loaded for a shard).
    pub runs: Vec<RunSpec>,
    /// Runs of the whole sweep, every shard together.
    pub total_runs: usize,
    /// The days of the day axis, in order (empty without one).
    pub days: Vec<String>,
    /// Hash of the sweep file and base scenario (shards must agree).
    pub hash: u64,
    /// What its progress line calls it ("sweep", or "benchmark" for a benchmark's runs).
    pub label: &'static str,
    /// The text errors about its runs are located in: the sweep file's, or the benchmark
    /// file's for a benchmark's runs (whose sweep text is generated).
    pub user_text: String,
}

/// Whether an entry uses forecasts (planners).
fn is_planner(e: &crate::scenario::SupervisorEntry) -> bool {
    crate::supervisor::registry::reads_forecasts(e)
}

fn fnv(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

impl Sweep {
    /// Reads and expands a sweep file; errors name the file, line and field.
    pub fn load(path: &Path) -> Result<Sweep> {
        Self::load_shard(path, None)
    }

    /// [`Self::load`] keeping only the runs of `shard` (`(i, n)`: ids with `id % n == i`), so
    /// a shard of a large sweep never lists the others. The run count, the budget and every
    /// axis value are checked before any run is listed.
    pub fn load_shard(path: &Path, shard: Option<(usize, usize)>) -> Result<Sweep> {
        let text = crate::files::read_document(path)?;
        Self::from_text(&text, path, shard)
    }

    /// [`Self::load_shard`] of a sweep file's `text`, read from (or made for) `path`: relative
    /// paths resolve against its directory and errors name it. A benchmark builds its runs
    /// through here.
    pub fn from_text(text: &str, path: &Path, shard: Option<(usize, usize)>) -> Result<Sweep> {
        let parsed = load::parse(text, path)?;
        let checked = load::check(&parsed)?;
        let mut planned = load::plan(&parsed, &checked, shard)?;
        let total = load::cost(&parsed, &checked, &mut planned)?;
        Ok(load::expand(parsed, checked, &planned, total, shard))
    }

    /// An error of run `run` said in the user's file: a day run whose weather does not cover
    /// it is the fault of the weather file of its year (`weather.YYYY`), or of the day itself
    /// (`axes.day`, a benchmark's `split.test`) when the base's own weather is used — not of the
    /// base's `time.start_utc`, which the day replaced.
    pub fn run_error(&self, mut e: Error, run: &RunSpec) -> Error {
        let Some(day) = run.day.as_deref() else {
            return e;
        };
        if e.field.as_deref() != Some("time.start_utc")
            || e.path.as_deref() != Some(&self.base_path)
        {
            return e;
        }
        let year = day.get(..4).unwrap_or(day);
        let field = if self.weather.contains_key(year) {
            format!("weather.{year}")
        } else if self.label == "benchmark" {
            "split.test".to_string()
        } else {
            "axes.day".to_string()
        };
        e.message = format!("day {day}: {}", e.message);
        e.field = Some(field);
        e.path = None;
        e.line = None;
        crate::scenario::locate(e, &self.user_text, &self.path)
    }

    /// The scenario of one run: the base with its seeds, forecast and parameters applied and only
    /// its supervisor kept.
    pub fn scenario_for(&self, run: &RunSpec) -> Result<Scenario> {
        let ctx = Applied {
            base_text: &self.base_text,
            base_path: &self.base_path,
            sweep_path: &self.path,
            weather: &self.weather,
            model_factors: &self.spec.model_factors,
        };
        apply(&ctx, run).map_err(|e| {
            let mut e = e;
            e.message = format!("run {} ({}): {}", run.id, run.supervisor, e.message);
            e
        })
    }
}

/// The base scenario (`base_text`, read from `base_path`) with one run's seeds, forecast and
/// parameters applied and only its supervisor kept; structural problems name `sweep_path`.
/// What [`apply`] applies runs to: the base, the sweep file (for errors), the weather files by
/// year and the model factors.
struct Applied<'a> {
    base_text: &'a str,
    base_path: &'a Path,
    sweep_path: &'a Path,
    weather: &'a std::collections::BTreeMap<String, PathBuf>,
    model_factors: &'a std::collections::BTreeMap<String, f64>,
}

/// The base scenario with one run's day, seeds, forecast, model factors and parameters applied
/// and only its supervisor kept; structural problems name the sweep file.
fn apply(ctx: &Applied, run: &RunSpec) -> Result<Scenario> {
    let (base_text, base_path, sweep_path) = (ctx.base_text, ctx.base_path, ctx.sweep_path);
    let mut v: toml::Table = toml::from_str(base_text)
        .map_err(|e| Error::new(ErrorKind::TomlSyntax, e.to_string()).in_file(base_path))?;
    let in_sweep = |field: &str, msg: String| Error::invalid(field, msg).in_file(sweep_path);
    let int = |field: &str, x: u64| {
        i64::try_from(x)
            .map(toml::Value::Integer)
            .map_err(|_| in_sweep(field, format!("{x} does not fit a TOML integer")))
    };
    let time = v
        .get_mut("time")
        .and_then(|t| t.as_table_mut())
        .ok_or_else(|| in_sweep("base", "no [time] table".into()))?;
    time.insert("seed".into(), int("axes.seed", run.seed)?);
    if let Some(day) = &run.day {
        let start = time.get("start_utc").and_then(|x| x.as_str()).unwrap_or("");
        let t0 = crate::config::parse_instant("time.start_utc", start)?;
        let t = start_of_day(t0, day).map_err(|m| in_sweep("axes.day", m))?;
        time.insert(
            "start_utc".into(),
            toml::Value::String(crate::time::format_utc(t)),
        );
        if let Some(file) = ctx.weather.get(day.get(..4).unwrap_or("")) {
            // Every nsrdb_year input reads the day's year.
            let mut set = 0;
            if let Some(inputs) = v.get_mut("inputs").and_then(|t| t.as_table_mut()) {
                for side in ["solar", "wind"] {
                    if let Some(t) = inputs
                        .get_mut(side)
                        .and_then(|s| s.get_mut("nsrdb_year"))
                        .and_then(|t| t.as_table_mut())
                    {
                        t.insert(
                            "path".into(),
                            toml::Value::String(file.display().to_string()),
                        );
                        set += 1;
                    }
                }
            }
            if set == 0 {
                return Err(in_sweep(
                    "weather",
                    "the base scenario has no [inputs.*.nsrdb_year] to read the year's file".into(),
                ));
            }
        }
    }
    if let Some(d) = run.demand_seed {
        let rega = v
            .get_mut("demand")
            .and_then(|t| t.get_mut("rega"))
            .and_then(|t| t.as_table_mut())
            .ok_or_else(|| in_sweep("axes.demand_seed", "no [demand.rega]".into()))?;
        rega.insert("seed_offset".into(), int("axes.demand_seed", d)?);
    }
    let entries = v
        .get_mut("supervisor")
        .and_then(|s| s.as_array_mut())
        .ok_or_else(|| in_sweep("base", "no [[supervisor]]".into()))?;
    let mut entry = entries
        .iter()
        .find(|e| e.get("name").and_then(|n| n.as_str()) == Some(run.supervisor.as_str()))
        .cloned()
        .ok_or_else(|| in_sweep("supervisors", format!("no supervisor `{}`", run.supervisor)))?;
    let t = entry
        .as_table_mut()
        .ok_or_else(|| in_sweep("supervisors", "not a table".into()))?;
    crate::supervisor::registry::set_model_factors(t, ctx.model_factors)
        .map_err(|m| in_sweep("model_factors", m))?;
    if run.forecast_spread.is_some() || run.forecast_seed.is_some() {
        let mut noisy = toml::Table::new();
        noisy.insert(
            "spread_1h".into(),
            toml::Value::Float(run.forecast_spread.unwrap_or(0.15)),
        );
        noisy.insert(
            "seed_offset".into(),
            int("axes.forecast_seed", run.forecast_seed.unwrap_or(0))?,
        );
        let mut f = toml::Table::new();
        f.insert("noisy".into(), toml::Value::Table(noisy));
        t.insert("forecast".into(), toml::Value::Table(f));
    }
    for (key, value) in &run.params {
        let mut parts: Vec<&str> = key.split('.').collect();
        let leaf = parts.pop().unwrap_or_default();
        let mut cur: &mut toml::Table = t;
        for p in parts {
            cur = cur
                .get_mut(p)
                .and_then(|x| x.as_table_mut())
                .ok_or_else(|| {
                    in_sweep(
                        "axes.param.key",
                        format!(
                            "`{key}`: supervisor `{}` has no table `{p}`",
                            run.supervisor
                        ),
                    )
                })?;
        }
        let val = match cur.get(leaf) {
            // An integer key stays an integer (a whole value within i64).
            Some(toml::Value::Integer(_)) if value.fract() == 0.0 && value.abs() < 9.0e15 => {
                toml::Value::Integer(crate::num::saturating_i64(*value))
            }
            _ => toml::Value::Float(*value),
        };
        cur.insert(leaf.into(), val);
    }
    v.insert("supervisor".into(), toml::Value::Array(vec![entry]));
    let text = toml::to_string(&v).map_err(|e| Error::internal(e.to_string()))?;
    Scenario::from_text(&text, base_path)
}

/// Writes `runs.csv`, `sweep.json` and — unless a shard — the summary and figures into `dir`.
pub fn write_outputs(
    dir: &Path,
    sweep: &Sweep,
    lines: &[String],
    shard: Option<(usize, usize)>,
) -> Result<Vec<PathBuf>> {
    let (text, mut written) = write_runs(dir, sweep, lines, shard)?;
    if shard.is_none() {
        let h = summary::header(sweep);
        let rows = summary::parse_rows(&text, &dir.join("runs.csv"), &h)?;
        let (csv, md) = summary::summary_text(sweep, &h, &rows)?;
        let figs = figures::draw(dir, sweep, &h, &rows)?;
        let mut md = md;
        if !figs.is_empty() {
            md.push_str("\n## Figures\n");
            for f in &figs {
                let rel = f.strip_prefix(dir).unwrap_or(f).display().to_string();
                md.push_str(&format!("\n![{rel}]({rel})\n"));
            }
        }
        crate::files::write_atomic(&dir.join("summary.csv"), csv.as_bytes())?;
        crate::files::write_atomic(&dir.join("summary.md"), md.as_bytes())?;
        written.extend([dir.join("summary.csv"), dir.join("summary.md")]);
        written.extend(figs);
    }
    Ok(written)
}

/// Writes `runs.csv` and `sweep.json` into `dir`; returns the text of `runs.csv` and the files.
pub fn write_runs(
    dir: &Path,
    sweep: &Sweep,
    lines: &[String],
    shard: Option<(usize, usize)>,
) -> Result<(String, Vec<PathBuf>)> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
    let h = summary::header(sweep);
    let text = format!(
        "{}\n{}",
        h.join(","),
        lines.iter().map(|l| format!("{l}\n")).collect::<String>()
    );
    crate::files::write_atomic(&dir.join("runs.csv"), text.as_bytes())?;
    let meta = summary::SweepMeta {
        name: sweep.name.clone(),
        hash: format!("{:016x}", sweep.hash),
        total_runs: sweep.total_runs,
        shard,
    };
    let json = serde_json::to_string_pretty(&meta).map_err(|e| Error::internal(e.to_string()))?;
    crate::files::write_atomic(&dir.join("sweep.json"), (json + "\n").as_bytes())?;
    Ok((text, vec![dir.join("runs.csv"), dir.join("sweep.json")]))
}

/// Merges shard directories of `sweep` into `dir`: the same `runs.csv`, summary and figures as
/// an unsharded run ([`summary::merge_rows`] checks the shards).
pub fn merge(dir: &Path, sweep: &Sweep, shard_dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let lines = summary::merge_rows(sweep, shard_dirs)?;
    write_outputs(dir, sweep, &lines, None)
}

/// Most runs a sweep may have at all, whatever the budget (ids stay exact in `f64`).
pub const MAX_SWEEP_RUNS: usize = 1 << 53;
/// Most parameter points per supervisor: each is applied and checked before the sweep starts.
pub const MAX_GRID_POINTS: usize = 10_000;

/// The start (Unix s) of a run on `day` (`YYYY-MM-DD`): that day at the base's UTC start clock.
fn start_of_day(base_start_unix_s: f64, day: &str) -> std::result::Result<f64, String> {
    let d: jiff::civil::Date = day.parse().map_err(|e: jiff::Error| e.to_string())?;
    crate::time::day_at_clock_of(d, base_start_unix_s)
}

/// The runs of one supervisor: `dims` are the counts of days, seeds, demand seeds, forecast
/// seeds, spreads and parameter points (innermost), starting at run `offset`.
struct Block {
    supervisor: String,
    planner: bool,
    dims: [usize; 6],
    axes: Vec<ParamAxis>,
    points: Vec<Vec<(String, f64)>>,
    offset: usize,
}

/// Every point of the product of `axes` (one empty point without axes).
fn grid_points(axes: &[ParamAxis]) -> Vec<Vec<(String, f64)>> {
    let mut points: Vec<Vec<(String, f64)>> = vec![Vec::new()];
    for axis in axes {
        points = points
            .into_iter()
            .flat_map(|pt| {
                axis.values.iter().map(move |v| {
                    let mut q = pt.clone();
                    q.push((axis.key.clone(), *v));
                    q
                })
            })
            .collect();
    }
    points
}

/// The run numbered `id` (below the sweep's total): its block, then the mixed-radix digits of
/// its place in the block; `base_seed` without a seed axis.
fn decode(id: usize, blocks: &[Block], a: &Axes, days: &[String], base_seed: u64) -> RunSpec {
    let blk = blocks
        .iter()
        .rev()
        .find(|b| b.offset <= id)
        .unwrap_or(&blocks[0]);
    let [_, ns, nd, nf, nx, np] = blk.dims.map(|d| d.max(1));
    let mut r = id - blk.offset;
    let pt = r % np;
    r /= np;
    let x = r % nx;
    r /= nx;
    let f = r % nf;
    r /= nf;
    let d = r % nd;
    r /= nd;
    let seed = r % ns;
    let day = r / ns;
    RunSpec {
        id,
        supervisor: blk.supervisor.clone(),
        day: days.get(day).cloned(),
        seed: a.seed.as_ref().map_or(base_seed, |l| l.nth(seed)),
        demand_seed: a.demand_seed.as_ref().map(|l| l.nth(d)),
        forecast_seed: None,
        forecast_spread: None,
        params: blk.points.get(pt).cloned().unwrap_or_default(),
    }
    .with_forecast(blk, a, f, x)
}

impl RunSpec {
    /// Sets the forecast axes of a planner's run (supervisors without forecasts have none).
    fn with_forecast(mut self, blk: &Block, a: &Axes, f: usize, x: usize) -> Self {
        if blk.planner {
            self.forecast_seed = a.forecast_seed.as_ref().map(|l| l.nth(f));
            self.forecast_spread = a.forecast_spread.as_ref().and_then(|v| v.get(x).copied());
        }
        self
    }
}
