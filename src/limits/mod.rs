//! The declared range of every numeric input field, in one place.
//!
//! Every number a user can give the workbench — scenario and sweep keys, the standalone
//! system files of `hwb plant`, the observation and state of `hwb decide`, the command-line
//! options, and the columns of data files — has exactly one entry here: its dotted key, its
//! closed (or, for the lower end, open) interval and its unit. The documents are checked
//! against these tables *before* they are deserialized, so a value out of range is refused
//! before anything is sized from it, with the file, line and key named; the cross-field rules
//! (`soc_min < soc_max`, a period a multiple of `dt_s`, hub height above the rotor's radius, …)
//! stay with the validation of each format. `hwb ranges` prints these tables (the book's
//! `docs/src/ranges.md` is that output).
//!
//! The ceilings are physical or practical, generous on purpose: 10 GW for a power, 100 GWh for
//! an energy, ten years for a time. Within them every model stays finite; beyond them a value
//! is a typo or an attack.
//!
//! Keys: `a.b` for tables, `a[]` for every element of an array (of tables or numbers), and
//! `a[][0]` for the first number of each pair in an array of pairs.

use crate::error::{Error, ErrorKind, Result, short};
use std::sync::atomic::{AtomicBool, Ordering};

mod tables;
pub use tables::{
    AIR_TEMP, CLI, COLUMNS, DEMAND, IRRADIANCE, MODEL_FACTORS, POI_LIMIT, PRESSURE,
    REGULATION_SIGNAL, WIND_DIR, WIND_SPEED,
};
use tables::{
    BATTERY, BENCHMARK, CALIBRATION, FORECAST, OBSERVATION, PVWATTS, SCENARIO_OWN, SWEEP,
    VARIABILITY_CLASS, WAKE, WIND_SYSTEM_OWN,
};

/// Largest power anywhere in the workbench, kW (10 GW: beyond the largest plants built).
pub const POWER_MAX_KW: f64 = 1e7;
/// Largest energy, kWh (100 GWh).
pub const ENERGY_MAX_KWH: f64 = 1e8;
/// Longest time or duration, s (ten years).
pub const TIME_MAX_S: f64 = 3.2e8;
/// Largest seed or seed offset: integers up to 2^53 are exact in every format that carries
/// them (TOML, JSON, the CSV outputs).
pub const SEED_MAX: f64 = 9_007_199_254_740_992.0;
/// Longest string value, bytes (names, paths, descriptions, time stamps).
pub const STRING_MAX_BYTES: usize = 4096;

/// Default cap on the work of one command, in component-steps of `crate::budget` (about a
/// minute of one core).
pub const MAX_WORK: f64 = 2e9;
/// Default cap on the memory one command may hold, bytes (the resource budget's, see
/// `crate::budget`; the CSV reader bounds its tables by it too).
pub const MAX_MEMORY_BYTES: f64 = 2e9;

/// Whether `--allow-large` lifted the caps of this process.
static ALLOW_LARGE: AtomicBool = AtomicBool::new(false);

/// Lifts every cap of this process (the CLI's `--allow-large`); data files are then read up
/// to [`crate::files::DATA_MAX_BYTES_LARGE`].
pub fn set_allow_large(yes: bool) {
    ALLOW_LARGE.store(yes, Ordering::Relaxed);
    crate::files::set_data_cap(if yes {
        crate::files::DATA_MAX_BYTES_LARGE
    } else {
        crate::files::DATA_MAX_BYTES_DEFAULT
    });
}

/// Whether the caps are lifted.
pub fn allow_large() -> bool {
    ALLOW_LARGE.load(Ordering::Relaxed)
}

/// One declared range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Dotted key (see the module documentation for array keys).
    pub key: &'static str,
    /// Lower end.
    pub lo: f64,
    /// Whether the lower end itself is excluded (`> lo` rather than `>= lo`).
    pub lo_open: bool,
    /// Upper end (included).
    pub hi: f64,
    /// Unit, for messages and the documentation (`-` when dimensionless).
    pub unit: &'static str,
}

/// `[lo, hi]`.
pub const fn c(key: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        key,
        lo,
        lo_open: false,
        hi,
        unit,
    }
}

/// `(lo, hi]`.
pub const fn o(key: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        key,
        lo,
        lo_open: true,
        hi,
        unit,
    }
}

impl Limit {
    /// Whether `v` lies in the range (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        above && v <= self.hi
    }

    /// The range as text: `(0, 3600] s`.
    pub fn describe(&self) -> String {
        let unit = if self.unit == "-" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!(
            "{}{}, {}]{unit}",
            if self.lo_open { "(" } else { "[" },
            short(self.lo),
            short(self.hi)
        )
    }

    /// `v` if it lies in the range; an error naming `field` (the key as written, with real
    /// indices) otherwise.
    pub fn check(&self, field: &str, v: f64) -> Result<f64> {
        if self.contains(v) {
            return Ok(v);
        }
        let kind = if v.is_finite() {
            ErrorKind::OutOfRange
        } else {
            ErrorKind::NonFinite
        };
        Err(Error::new(
            kind,
            format!("must lie in {}, got {}", self.describe(), short(v)),
        )
        .with_field(field))
    }
}

/// A table of declared ranges: groups of limits, each under a key prefix (`battery.`,
/// `supervisor[].fo.`). Groups are shared, not copied: the FO gains are declared once, next to
/// their struct, and appear under `[supervisor.fo]` and `[supervisor.fo_switching]`.
#[derive(Debug, Clone, Default)]
pub struct Ranges {
    groups: Vec<(String, &'static [Limit])>,
}

impl Ranges {
    /// A table of `groups`, each `(prefix, limits)`.
    pub fn of(groups: &[(&str, &'static [Limit])]) -> Self {
        Ranges::default().with_groups("", groups)
    }

    /// This table with `limits` added under `prefix`.
    pub fn with(mut self, prefix: &str, limits: &'static [Limit]) -> Self {
        self.groups.push((prefix.to_string(), limits));
        self
    }

    /// This table with `groups` added, each under `prefix` followed by its own prefix.
    pub fn with_groups(mut self, prefix: &str, groups: &[(&str, &'static [Limit])]) -> Self {
        for (p, l) in groups {
            self.groups.push((format!("{prefix}{p}"), l));
        }
        self
    }

    /// The limit of normalized key `key`, if declared.
    pub fn find(&self, key: &str) -> Option<&'static Limit> {
        self.groups.iter().find_map(|(prefix, limits)| {
            let rest = key.strip_prefix(prefix.as_str())?;
            limits.iter().find(|l| l.key == rest)
        })
    }

    /// Every row as (full key, limit), in declaration order.
    pub fn rows(&self) -> impl Iterator<Item = (String, &'static Limit)> + '_ {
        self.groups
            .iter()
            .flat_map(|(p, ls)| ls.iter().map(move |l| (format!("{p}{}", l.key), l)))
    }
}

/// The scenario's own ranges (everything but the supervisors' kind tables, which each kind
/// declares itself: the registry adds them under `supervisor[].<kind>.`).
pub fn scenario_base() -> &'static Ranges {
    static BASE: std::sync::OnceLock<Ranges> = std::sync::OnceLock::new();
    BASE.get_or_init(|| {
        let mut r = Ranges::of(&[("", SCENARIO_OWN), ("supervisor[].forecast.", FORECAST)])
            .with("battery.", BATTERY)
            .with("wind.wake.", WAKE);
        for class in ["clear", "broken", "overcast"] {
            r = r.with(
                &format!("inputs.solar.nsrdb_year.variability.{class}."),
                VARIABILITY_CLASS,
            );
        }
        r
    })
}

/// The ranges of a kind-agnostic document.
fn table(kind: Doc) -> Ranges {
    match kind {
        Doc::Sweep => Ranges::of(&[("", SWEEP), ("model_factors.", MODEL_FACTORS)]),
        Doc::Benchmark => Ranges::of(&[("", BENCHMARK)]),
        Doc::Calibration => Ranges::of(&[("factors.", MODEL_FACTORS), ("", CALIBRATION)]),
        Doc::PvWatts => Ranges::of(&[("", PVWATTS)]),
        Doc::WindSystem => Ranges::of(&[("", WIND_SYSTEM_OWN), ("wake.", WAKE)]),
        Doc::Battery => Ranges::of(&[("", BATTERY)]),
        Doc::Observation => Ranges::of(&[("", OBSERVATION)]),
    }
}

/// The kinds of document whose fields are declared here. (Scenario files and `hwb decide`'s
/// states hold the supervisors' own tables: their ranges are assembled by the supervisor
/// registry, `crate::supervisor::registry::scenario_ranges` and `state_ranges`.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Doc {
    /// A sweep file.
    Sweep,
    /// A benchmark file.
    Benchmark,
    /// A calibration file.
    Calibration,
    /// `hwb plant solar`'s system file.
    PvWatts,
    /// `hwb plant wind`'s system file.
    WindSystem,
    /// `hwb plant battery`'s system file (the scenario's `[battery]` keys).
    Battery,
    /// `hwb decide`'s observation.
    Observation,
}

impl Doc {
    /// Every kind, in the order the documentation lists them.
    pub const ALL: [Doc; 7] = [
        Doc::Sweep,
        Doc::Benchmark,
        Doc::Calibration,
        Doc::WindSystem,
        Doc::PvWatts,
        Doc::Battery,
        Doc::Observation,
    ];

    /// A heading for the documentation.
    pub fn title(self) -> &'static str {
        match self {
            Doc::Sweep => "sweep files",
            Doc::Benchmark => "benchmark files",
            Doc::Calibration => "calibration files (`hwb calibrate`)",
            Doc::PvWatts => "`hwb plant solar` system files",
            Doc::WindSystem => "`hwb plant wind` system files",
            Doc::Battery => "`hwb plant battery` system files",
            Doc::Observation => "`hwb decide --observation`",
        }
    }

    /// The declared ranges of this kind.
    pub fn ranges(self) -> &'static Ranges {
        use std::sync::OnceLock;
        static TABLES: [OnceLock<Ranges>; 7] = [const { OnceLock::new() }; 7];
        let i = Doc::ALL.iter().position(|d| *d == self).unwrap_or(0);
        TABLES[i].get_or_init(|| table(self))
    }
}

/// The limit of a data-file quantity (an entry of [`COLUMNS`]).
pub fn column(quantity: &str) -> &'static Limit {
    COLUMNS
        .iter()
        .find(|l| l.key == quantity)
        .unwrap_or(&UNBOUNDED)
}

/// The limit of a command-line option (an entry of [`CLI`]).
pub fn cli(option: &str) -> &'static Limit {
    CLI.iter().find(|l| l.key == option).unwrap_or(&UNBOUNDED)
}

/// What an undeclared quantity falls back to: finite values only.
static UNBOUNDED: Limit = c("value", f64::MIN, f64::MAX, "-");

/// A key as written (`supervisor[2].fo.eta`) and normalized (`supervisor[].fo.eta`).
#[derive(Debug, Clone, Default)]
struct KeyPath {
    real: String,
    norm: String,
    /// The normalized key with the last index kept (`demand.rega.base_profile_kw[][0]`).
    last_index: String,
}

impl KeyPath {
    fn key(&self, k: &str) -> KeyPath {
        let join = |p: &str| {
            if p.is_empty() {
                k.to_string()
            } else {
                format!("{p}.{k}")
            }
        };
        KeyPath {
            real: join(&self.real),
            norm: join(&self.norm),
            last_index: join(&self.norm),
        }
    }

    fn index(&self, i: usize) -> KeyPath {
        KeyPath {
            real: format!("{}[{i}]", self.real),
            norm: format!("{}[]", self.norm),
            last_index: format!("{}[{i}]", self.norm),
        }
    }
}

/// Checks a number at `path` against the declared table of `doc`. A key without a declared
/// range is left to the format's own parser (which refuses unknown keys); that every known
/// numeric key is declared is a test of this module.
fn check_number(r: &Ranges, path: &KeyPath, v: f64) -> Result<()> {
    let limit = r.find(&path.norm).or_else(|| r.find(&path.last_index));
    match limit {
        Some(l) => l.check(&path.real, v).map(|_| ()),
        None if !v.is_finite() => Err(Error::new(
            ErrorKind::NonFinite,
            format!("must be finite, got {v}"),
        )
        .with_field(&path.real)),
        None => Ok(()),
    }
}

/// Checks a string value: bounded length, no control characters (a NUL in a path or name
/// otherwise surfaces as a raw I/O error far from its key).
pub fn check_string(field: &str, s: &str) -> Result<()> {
    if s.len() > STRING_MAX_BYTES {
        return Err(Error::invalid(
            field,
            format!(
                "is {} bytes long; at most {STRING_MAX_BYTES} are allowed",
                s.len()
            ),
        ));
    }
    if let Some(ch) = s.chars().find(|c| c.is_control() && *c != '\t') {
        return Err(Error::invalid(
            field,
            format!("contains the control character {:?}", ch),
        ));
    }
    Ok(())
}

/// Largest integer every f64 holds exactly (2^53): ranges are checked in f64, where 2^53 + 1
/// would round onto a bound of 2^53 and pass.
const EXACT_INTEGER_MAX: u64 = 1 << 53;

fn inexact(path: &KeyPath, v: impl std::fmt::Display) -> Error {
    Error::invalid(
        &path.real,
        format!("{v} is beyond ±2^53, where integers are no longer exact (and every range ends)"),
    )
}

fn walk_toml(doc: &Ranges, v: &toml::Value, path: &KeyPath) -> Result<()> {
    match v {
        toml::Value::Integer(i) if i.unsigned_abs() > EXACT_INTEGER_MAX => Err(inexact(path, i)),
        toml::Value::Integer(i) => check_number(doc, path, *i as f64),
        toml::Value::Float(f) => check_number(doc, path, *f),
        toml::Value::String(s) => check_string(&path.real, s),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| walk_toml(doc, x, &path.index(i))),
        toml::Value::Table(t) => t.iter().try_for_each(|(k, x)| {
            check_string(&path.key("<key>").real, k)?;
            walk_toml(doc, x, &path.key(k))
        }),
        toml::Value::Boolean(_) | toml::Value::Datetime(_) => Ok(()),
    }
}

fn walk_json(doc: &Ranges, v: &serde_json::Value, path: &KeyPath) -> Result<()> {
    match v {
        serde_json::Value::Number(n)
            if n.as_i64()
                .map(i64::unsigned_abs)
                .or(n.as_u64())
                .is_some_and(|u| u > EXACT_INTEGER_MAX) =>
        {
            Err(inexact(path, n))
        }
        serde_json::Value::Number(n) => check_number(doc, path, n.as_f64().unwrap_or(f64::NAN)),
        serde_json::Value::String(s) => check_string(&path.real, s),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| walk_json(doc, x, &path.index(i))),
        serde_json::Value::Object(m) => m.iter().try_for_each(|(k, x)| {
            check_string(&path.key("<key>").real, k)?;
            walk_json(doc, x, &path.key(k))
        }),
        serde_json::Value::Bool(_) | serde_json::Value::Null => Ok(()),
    }
}

/// The root of a walk: keys are looked up under `norm_prefix` and reported under
/// `real_prefix` (empty: relative to the table being checked).
fn root(norm_prefix: &str, real_prefix: &str) -> KeyPath {
    KeyPath {
        real: real_prefix.to_string(),
        norm: norm_prefix.to_string(),
        last_index: norm_prefix.to_string(),
    }
}

/// Checks every number and string of a parsed TOML document of kind `doc` against the
/// declared ranges.
pub fn check_toml(doc: &Ranges, table: &toml::Table) -> Result<()> {
    check_toml_at(doc, table, "", "")
}

/// [`check_toml`] for a table found at `norm_prefix` (`supervisor[].fo`) of a document of
/// kind `doc`, its errors naming keys after `real_prefix`.
pub fn check_toml_at(
    doc: &Ranges,
    table: &toml::Table,
    norm_prefix: &str,
    real_prefix: &str,
) -> Result<()> {
    let r = root(norm_prefix, real_prefix);
    table.iter().try_for_each(|(k, x)| {
        check_string("<key>", k)?;
        walk_toml(doc, x, &r.key(k))
    })
}

/// Checks a value built in code (a parameter struct) against the ranges of the table it
/// would be read from, `norm_prefix` of `doc`; errors name keys relative to that table. The
/// value goes through TOML, which keeps NaN and infinities (JSON would turn them into null).
pub fn check_serialized<T: serde::Serialize>(
    doc: &Ranges,
    value: &T,
    norm_prefix: &str,
) -> Result<()> {
    let v = toml::Value::try_from(value)
        .map_err(|e| Error::internal(format!("cannot check {norm_prefix}: {e}")))?;
    match v {
        toml::Value::Table(t) => check_toml_at(doc, &t, norm_prefix, ""),
        other => walk_toml(doc, &other, &root(norm_prefix, "")),
    }
}

/// Checks a JSON document of kind `doc` (observation, state) against the declared ranges,
/// looked up under `norm_prefix`.
pub fn check_json(doc: &Ranges, value: &serde_json::Value, norm_prefix: &str) -> Result<()> {
    walk_json(doc, value, &root(norm_prefix, ""))
}

/// Every numeric leaf of `value` (a serialized, fully defaulted document) whose key has no
/// declared range: empty when the table covers the format (a test of every shipped file).
pub fn undeclared(doc: &Ranges, value: &serde_json::Value) -> Vec<String> {
    fn go(doc: &Ranges, v: &serde_json::Value, path: &KeyPath, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Number(_)
                if doc.find(&path.norm).is_none() && doc.find(&path.last_index).is_none() =>
            {
                out.push(path.norm.clone());
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    go(doc, x, &path.index(i), out);
                }
            }
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    go(doc, x, &path.key(k), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    go(doc, value, &KeyPath::default(), &mut out);
    out.sort();
    out.dedup();
    out
}

/// The declared ranges as Markdown (what `hwb ranges` prints and the book shows): each
/// `(title, table)` of `docs`, then the data-file columns and the command-line options.
pub fn markdown(docs: &[(&str, &Ranges)]) -> String {
    let mut s = String::new();
    for (title, r) in docs {
        s.push_str(&format!("\n**{title}**\n\n| key | range |\n|---|---|\n"));
        for (key, l) in r.rows() {
            s.push_str(&format!("| `{key}` | {} |\n", l.describe()));
        }
    }
    s.push_str("\n**data-file columns** (by quantity)\n\n| quantity | range |\n|---|---|\n");
    for l in COLUMNS {
        s.push_str(&format!("| `{}` | {} |\n", l.key, l.describe()));
    }
    s.push_str("\n**command-line options**\n\n| option | range |\n|---|---|\n");
    for l in CLI {
        s.push_str(&format!("| `{}` | {} |\n", l.key, l.describe()));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_is_declared_once() {
        let docs: Vec<Ranges> = Doc::ALL
            .iter()
            .map(|d| d.ranges().clone())
            .chain([scenario_base().clone()])
            .collect();
        for r in &docs {
            let mut keys: Vec<String> = r.rows().map(|(k, _)| k).collect();
            let n = keys.len();
            keys.sort();
            keys.dedup();
            assert_eq!(keys.len(), n, "{r:?} declares a key twice");
            for (_, l) in r.rows() {
                assert!(
                    l.lo <= l.hi && l.lo.is_finite() && l.hi.is_finite(),
                    "{l:?}"
                );
            }
        }
    }

    #[test]
    fn values_are_checked_with_real_indices() {
        static ETA: &[Limit] = &[o("eta", 0.0, 1e3, "-")];
        let sc = scenario_base().clone().with("supervisor[].fo.", ETA);
        let t: toml::Table = toml::from_str(
            "[[supervisor]]\nname = \"a\"\n[[supervisor]]\nname = \"b\"\n[supervisor.fo]\neta = -1\n",
        )
        .unwrap();
        let e = check_toml(&sc, &t).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("supervisor[1].fo.eta"));
        assert_eq!(e.kind, ErrorKind::OutOfRange);
        let t: toml::Table = toml::from_str("[time]\ndt_s = nan\n").unwrap();
        let e = check_toml(&sc, &t).unwrap_err();
        assert_eq!(
            (e.kind, e.field.as_deref()),
            (ErrorKind::NonFinite, Some("time.dt_s"))
        );
        let t: toml::Table =
            toml::from_str("[demand.rega]\nbase_profile_kw = [[0, 5], [10, -5]]\n").unwrap();
        let e = check_toml(&sc, &t).unwrap_err();
        assert_eq!(
            e.field.as_deref(),
            Some("demand.rega.base_profile_kw[1][1]")
        );
        let t: toml::Table = toml::from_str("name = \"a\\u0000b\"\n").unwrap();
        assert!(check_toml(&sc, &t).is_err());
        let t: toml::Table = toml::from_str("charge_rate_kw = 1e300\n").unwrap();
        let e = check_toml(Doc::Battery.ranges(), &t).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("charge_rate_kw"));
    }

    #[test]
    fn a_group_is_found_under_its_prefix_only() {
        static A: &[Limit] = &[c("x", 0.0, 1.0, "-")];
        let r = Ranges::of(&[("fo.", A), ("fo_switching.milp.", A)]);
        assert!(r.find("fo.x").is_some());
        assert!(r.find("fo_switching.milp.x").is_some());
        assert!(r.find("fo_switching.x").is_none());
        assert!(r.find("x").is_none());
        let rows: Vec<String> = r.rows().map(|(k, _)| k).collect();
        assert_eq!(rows, ["fo.x", "fo_switching.milp.x"]);
    }

    #[test]
    fn the_documentation_lists_every_table() {
        let mut docs = vec![("scenario files", scenario_base())];
        docs.extend(Doc::ALL.iter().map(|d| (d.title(), d.ranges())));
        let md = markdown(&docs);
        for doc in Doc::ALL {
            assert!(md.contains(doc.title()));
        }
        assert!(md.contains("| `time.dt_s` | [0.001, 3600] s |"), "{md}");
    }
}
