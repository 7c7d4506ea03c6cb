//! Benchmarks: every supervisor of a base scenario on many real days × seeds, with the model
//! factors of the planners fitted on training days only (`hwb calibrate`), and paired
//! statistics of each supervisor against a reference on the test days.
//!
//! A benchmark file names the base scenario (one day on a weather year), the supervisors, the
//! reference, the seeds, the weather file of each year, the split into training and test days,
//! and the calibration file. Its runs are a sweep (`crate::sweep`): the test days as the `day`
//! axis and the seeds as the `seed` axis, so execution, sharding and merging are the sweep's
//! own. The report reads the sweep's `runs.csv`: per supervisor the mean and median of each
//! daily metric (a day's value is the mean over its seeds), and against the reference the mean
//! paired difference with a seeded bootstrap interval over days (seeds resampled within days),
//! the Wilcoxon signed-rank p-value of the per-day differences, and win/tie/loss counts.

pub mod calibrate;
pub mod figures;
pub mod report;

use crate::error::{Error, Result};
use crate::sweep::{DayList, SeedList, Sweep};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Training and test days.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Split {
    /// Days the model factors are fitted on.
    pub train: DayList,
    /// Days the supervisors are scored on.
    pub test: DayList,
}

fn default_resamples() -> usize {
    2000
}
fn default_confidence() -> f64 {
    0.95
}

/// A benchmark file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BenchmarkSpec {
    /// Name (default: the file stem); outputs go to `<out>/<name>/`.
    pub name: Option<String>,
    /// The base scenario (one day on a weather year), relative to the benchmark file.
    pub base: PathBuf,
    /// Supervisors (entry names of the base) to run; default all.
    #[serde(default)]
    pub supervisors: Vec<String>,
    /// The supervisor every other is compared with.
    pub reference: String,
    /// Seeds per day.
    pub seeds: SeedList,
    /// The weather file of each year (`"2017" = "..."`), relative to the benchmark file.
    #[serde(default)]
    pub weather: BTreeMap<String, PathBuf>,
    /// Training and test days.
    pub split: Split,
    /// The calibration file `hwb calibrate` writes (relative to the benchmark file); absent:
    /// the base's own factors, and the report says so.
    pub calibration: Option<PathBuf>,
    /// Bootstrap resamples of the paired intervals (at least 2000).
    #[serde(default = "default_resamples")]
    pub bootstrap_resamples: usize,
    /// Level of the intervals.
    #[serde(default = "default_confidence")]
    pub confidence: f64,
}

/// Model factors fitted on training days (`hwb calibrate`'s output).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// The benchmark it was fitted for.
    pub benchmark: String,
    /// The days it was fitted on.
    pub fitted_on: Vec<String>,
    /// The factors (`wind_efficiency`, `solar_derate`).
    pub factors: BTreeMap<String, f64>,
    /// What each factor was fitted from: the measured energy and the model's at a factor of 1,
    /// MWh.
    #[serde(default)]
    pub evidence: BTreeMap<String, [f64; 2]>,
}

/// A loaded benchmark: its spec, days, calibration and the sweep of its test runs.
#[derive(Debug, Clone)]
pub struct Benchmark {
    /// Name.
    pub name: String,
    /// The benchmark file.
    pub path: PathBuf,
    /// Its spec.
    pub spec: BenchmarkSpec,
    /// Training days, in order.
    pub train: Vec<String>,
    /// Test days, in order.
    pub test: Vec<String>,
    /// The calibration applied (if any) and its file.
    pub calibration: Option<(PathBuf, Calibration)>,
    /// The test runs.
    pub sweep: Sweep,
}

/// Fewest bootstrap resamples a benchmark reports with.
pub const MIN_RESAMPLES: usize = 2000;

impl Benchmark {
    /// Reads a benchmark (its test runs, or the shard's); errors name the file, line and field.
    pub fn load(path: &Path, shard: Option<(usize, usize)>) -> Result<Benchmark> {
        let (spec, text) = read_spec(path)?;
        let located = |e: Error| crate::scenario::locate(e, &text, path);
        let name = name_of(&spec, path, &text)?;
        let (train, test) = days_of(&spec).map_err(located)?;
        let bad = |f: &str, m: String| located(Error::invalid(f, m));
        // A repeated seed or supervisor would count twice in the paired statistics.
        match &spec.seeds {
            SeedList::List(v) if v.is_empty() => return Err(bad("seeds", "no seed".into())),
            SeedList::List(v) => {
                if let Some(i) = (1..v.len()).find(|&i| v[..i].contains(&v[i])) {
                    return Err(bad(
                        &format!("seeds[{i}]"),
                        format!("seed {} named twice", v[i]),
                    ));
                }
            }
            SeedList::Range { from, to } if to < from => {
                return Err(bad("seeds", format!("the range {from}..{to} is reversed")));
            }
            SeedList::Range { .. } => {}
        }
        // An explicitly empty list is a mistake, not "all" (which is the key left out).
        if spec.supervisors.is_empty()
            && toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.contains_key("supervisors"))
        {
            return Err(bad(
                "supervisors",
                "no supervisor (leave the key out for all)".into(),
            ));
        }
        if let Some(i) = (1..spec.supervisors.len())
            .find(|&i| spec.supervisors[..i].contains(&spec.supervisors[i]))
        {
            return Err(bad(
                &format!("supervisors[{i}]"),
                format!("`{}` named twice", spec.supervisors[i]),
            ));
        }
        if spec.bootstrap_resamples < MIN_RESAMPLES {
            return Err(bad(
                "bootstrap_resamples",
                format!("at least {MIN_RESAMPLES}"),
            ));
        }
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let calibration = match &spec.calibration {
            None => None,
            // Factors are fitted on training days (`hwb calibrate` refuses a benchmark without
            // any), so a calibration beside an empty training list was set by hand.
            Some(_) if train.is_empty() => {
                return Err(bad(
                    "calibration",
                    "the benchmark has no training day, so no calibration can have been fitted \
                     for it (remove the key, or name training days and run `hwb calibrate`)"
                        .into(),
                ));
            }
            Some(p) => {
                let file = dir.join(p);
                let problem = crate::files::not_a_file(&file);
                if let Some(why) = problem.as_ref().filter(|_| file.exists()) {
                    return Err(bad("calibration", why.clone()));
                }
                if problem.is_none() {
                    let c = read_calibration(&file)?;
                    if c.benchmark != name {
                        return Err(bad(
                            "calibration",
                            format!(
                                "{} was fitted for benchmark `{}`, not `{name}`",
                                file.display(),
                                c.benchmark
                            ),
                        ));
                    }
                    if let Some(d) = c.fitted_on.iter().find(|d| test.contains(d)) {
                        return Err(bad(
                            "calibration",
                            format!(
                                "{} was fitted on {d}, a test day: factors fitted on test days \
                                 are not reported (run `hwb calibrate` on this benchmark)",
                                file.display()
                            ),
                        ));
                    }
                    if c.fitted_on != train {
                        return Err(bad(
                            "calibration",
                            format!(
                                "{} was fitted on other days than this benchmark's training \
                                 days: run `hwb calibrate {}`",
                                file.display(),
                                path.display()
                            ),
                        ));
                    }
                    Some((file, c))
                } else {
                    return Err(bad(
                        "calibration",
                        format!(
                            "no file {} yet: run `hwb calibrate {}` first",
                            file.display(),
                            path.display()
                        ),
                    ));
                }
            }
        };
        let factors = calibration
            .as_ref()
            .map(|(_, c)| c.factors.clone())
            .unwrap_or_default();
        // The base and the weather files are checked by the sweep (named at `base` and
        // `weather.YYYY`, the same keys here, relocated by `in_benchmark_terms`).
        let sweep_text = sweep_text(&name, &spec, &test, &factors, &dir)?;
        let mut sweep = Sweep::from_text(&sweep_text, path, shard)
            .map_err(|e| in_benchmark_terms(e, path, &text))?;
        sweep.label = "benchmark";
        sweep.user_text = text.clone();
        if !sweep.spec.supervisors.contains(&spec.reference) && !spec.supervisors.is_empty() {
            return Err(bad(
                "reference",
                format!("`{}` is not among the supervisors", spec.reference),
            ));
        }
        sweep.base.supervisor(&spec.reference).map_err(|_| {
            bad(
                "reference",
                format!("the base scenario has no supervisor `{}`", spec.reference),
            )
        })?;
        Ok(Benchmark {
            name,
            path: path.to_path_buf(),
            spec,
            train,
            test,
            calibration,
            sweep,
        })
    }
}

/// An error about the sweep a benchmark generates, said in the benchmark file's keys and
/// lines (the generated text is never seen by the user); errors about other files (the base
/// scenario, weather files) pass unchanged.
fn in_benchmark_terms(mut e: Error, path: &Path, text: &str) -> Error {
    if e.path.as_deref() != Some(path) {
        return e;
    }
    let field = e.field.take().map(|f| {
        if let Some(rest) = f.strip_prefix("axes.seed") {
            format!("seeds{rest}")
        } else if f.starts_with("axes.day") {
            "split.test".to_string()
        } else if f.starts_with("model_factors") {
            "calibration".to_string()
        } else {
            f
        }
    });
    e.field = field;
    // Messages name keys too (a budget's "keys responsible").
    e.message = e
        .message
        .replace("axes.day", "split.test")
        .replace("axes.seed", "seeds")
        .replace("model_factors", "calibration");
    e.line = None;
    e.path = None;
    crate::scenario::locate(e, text, path)
}

/// Reads a TOML document of kind `doc`: range-checked before it is deserialized, errors
/// naming the file and line; returns it with its text.
fn read_checked<T: serde::de::DeserializeOwned>(
    path: &Path,
    doc: crate::limits::Doc,
) -> Result<(T, String)> {
    let text = crate::files::read_document(path)?;
    let located = |e: Error| crate::scenario::locate(e, &text, path);
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| crate::scenario::toml_error(&e, &text, path))?;
    crate::limits::check_toml(doc.ranges(), &table).map_err(located)?;
    let value: T =
        toml::from_str(&text).map_err(|e| crate::scenario::toml_error(&e, &text, path))?;
    Ok((value, text))
}

/// Reads and range-checks a benchmark file.
fn read_spec(path: &Path) -> Result<(BenchmarkSpec, String)> {
    read_checked(path, crate::limits::Doc::Benchmark)
}

/// The benchmark's name: its `name`, or the file stem; an identifier (errors located in
/// `text`).
fn name_of(spec: &BenchmarkSpec, path: &Path, text: &str) -> Result<String> {
    let name = spec.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map_or(String::new(), |s| s.to_string_lossy().into_owned())
    });
    crate::scenario::require_identifier("name", &name)
        .map_err(|e| crate::scenario::locate(e, text, path))?;
    Ok(name)
}

/// The training and test days; a day in both is refused.
fn days_of(spec: &BenchmarkSpec) -> Result<(Vec<String>, Vec<String>)> {
    let train = spec.split.train.expand("split.train")?;
    let test = spec.split.test.expand("split.test")?;
    if let Some(d) = test.iter().find(|d| train.contains(d)) {
        return Err(Error::invalid(
            "split.test",
            format!("{d} is also a training day: the split must be disjoint"),
        ));
    }
    if test.is_empty() {
        return Err(Error::invalid("split.test", "no test day"));
    }
    Ok((train, test))
}

/// The sweep file of the runs on `days`: the base, the supervisors, the weather by year, the
/// model factors, and the days × seeds axes (paths made absolute against `dir`).
fn sweep_text(
    name: &str,
    spec: &BenchmarkSpec,
    days: &[String],
    factors: &BTreeMap<String, f64>,
    dir: &Path,
) -> Result<String> {
    // Absolute, since the sweep resolves relative paths against the benchmark's directory.
    let abs = |p: &Path| -> Result<String> {
        std::path::absolute(dir.join(p))
            .map(|a| a.display().to_string())
            .map_err(|e| Error::io(p, &e))
    };
    let mut t = toml::Table::new();
    t.insert("name".into(), toml::Value::String(name.into()));
    t.insert("base".into(), toml::Value::String(abs(&spec.base)?));
    if !spec.supervisors.is_empty() {
        t.insert(
            "supervisors".into(),
            toml::Value::Array(
                spec.supervisors
                    .iter()
                    .map(|s| toml::Value::String(s.clone()))
                    .collect(),
            ),
        );
    }
    let mut w = toml::Table::new();
    for (y, p) in &spec.weather {
        w.insert(y.clone(), toml::Value::String(abs(p)?));
    }
    t.insert("weather".into(), toml::Value::Table(w));
    let mut f = toml::Table::new();
    for (k, v) in factors {
        f.insert(k.clone(), toml::Value::Float(*v));
    }
    t.insert("model_factors".into(), toml::Value::Table(f));
    let mut axes = toml::Table::new();
    axes.insert(
        "day".into(),
        toml::Value::Array(
            days.iter()
                .map(|d| toml::Value::String(d.clone()))
                .collect(),
        ),
    );
    let seeds = toml::Value::try_from(&spec.seeds).map_err(|e| Error::internal(e.to_string()))?;
    axes.insert("seed".into(), seeds);
    t.insert("axes".into(), toml::Value::Table(axes));
    toml::to_string(&t).map_err(|e| Error::internal(e.to_string()))
}

/// Reads a calibration file; errors name the file and line.
pub fn read_calibration(path: &Path) -> Result<Calibration> {
    let (c, text): (Calibration, String) = read_checked(path, crate::limits::Doc::Calibration)?;
    let located = |e: Error| crate::scenario::locate(e, &text, path);
    for k in c.factors.keys() {
        if !crate::supervisor::registry::MODEL_FACTORS.contains(&k.as_str()) {
            return Err(located(Error::invalid(
                format!("factors.{k}"),
                format!(
                    "not a model factor; expected one of {:?}",
                    crate::supervisor::registry::MODEL_FACTORS
                ),
            )));
        }
    }
    Ok(c)
}

/// Writes a benchmark's outputs into `dir` from its runs' CSV lines: `runs.csv` and
/// `sweep.json` (as a sweep's), and — unless a shard — the report.
pub fn write_outputs(
    dir: &Path,
    bench: &Benchmark,
    lines: &[String],
    shard: Option<(usize, usize)>,
) -> Result<Vec<PathBuf>> {
    let (text, mut written) = crate::sweep::write_runs(dir, &bench.sweep, lines, shard)?;
    if shard.is_none() {
        let h = crate::sweep::summary::header(&bench.sweep);
        let rows = crate::sweep::summary::parse_rows(&text, &dir.join("runs.csv"), &h)?;
        let r = report::build(bench, &h, &rows)?;
        let figs = figures::draw(dir, &r)?;
        written.extend(report::write(dir, &r, &figs)?);
    }
    Ok(written)
}

/// Merges shard directories of `bench` into `dir` (the same files as an unsharded run).
pub fn merge(dir: &Path, bench: &Benchmark, shard_dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let lines = crate::sweep::summary::merge_rows(&bench.sweep, shard_dirs)?;
    write_outputs(dir, bench, &lines, None)
}
