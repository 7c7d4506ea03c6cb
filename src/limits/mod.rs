//! The declared range of every numeric input field, in one place.
//!
//! Every number a user can give the workbench — scenario and sweep keys, the standalone
//! system files of `hwb plant`, the observation and state of `hwb decide`, the command-line
//! options, and the columns of data files — has exactly one entry here: its dotted key, its
//! closed (or, for the lower end, open) interval and its unit. The documents are checked
//! against these tables *before* they are deserialized, so a value out of range is refused
//! before anything is sized from it, with the file, line and key named; the cross-field rules
//! (`soc_min < soc_max`, a period a multiple of `dt_s`, hub height above the rotor's radius, …)
//! stay with the validation of each format. `hwb ranges` prints these tables (the README's
//! "Declared ranges" section is that output).
//!
//! The ceilings are physical or practical, generous on purpose: 10 GW for a power, 100 GWh for
//! an energy, ten years for a time. Within them every model stays finite; beyond them a value
//! is a typo or an attack.
//!
//! Keys: `a.b` for tables, `a[]` for every element of an array (of tables or numbers), and
//! `a[][0]` for the first number of each pair in an array of pairs.
// Parsed numbers reach integers only through `crate::num`'s checked conversions.
#![deny(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_possible_wrap
)]

use crate::error::{Error, ErrorKind, Result, short};
use std::sync::atomic::{AtomicBool, Ordering};

mod tables;
pub use tables::{
    AIR_TEMP, CLI, COLUMNS, DEMAND, IRRADIANCE, POI_LIMIT, PRESSURE, REGULATION_SIGNAL, WIND_DIR,
    WIND_SPEED,
};
use tables::{
    BATTERY, BENCHMARK, CALIBRATION, FO_COMMON, MODEL_FACTORS, OBSERVATION, PLANNER_MODELS,
    PVWATTS, SCENARIO_OWN, STATE, SWEEP, VARIABILITY_CLASS, WAKE, WEIGHTS, WIND_SYSTEM_OWN,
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
const fn c(key: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        key,
        lo,
        lo_open: false,
        hi,
        unit,
    }
}

/// `(lo, hi]`.
const fn o(key: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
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

/// The limits of a document kind, with shared groups expanded under their prefixes.
fn table(kind: Doc) -> Vec<Limit> {
    // The expanded keys must outlive the call; they are built once per kind.
    fn leak(prefix: &str, group: &[Limit]) -> Vec<Limit> {
        group
            .iter()
            .map(|l| Limit {
                key: Box::leak(format!("{prefix}{}", l.key).into_boxed_str()),
                ..*l
            })
            .collect()
    }
    match kind {
        Doc::Scenario => {
            let mut v = SCENARIO_OWN.to_vec();
            v.extend(leak("battery.", BATTERY));
            v.extend(leak("wind.wake.", WAKE));
            for class in ["clear", "broken", "overcast"] {
                let prefix = format!("inputs.solar.nsrdb_year.variability.{class}.");
                v.extend(leak(&prefix, VARIABILITY_CLASS));
            }
            v.extend(leak("supervisor[].fo.", FO_COMMON));
            v.extend(leak("supervisor[].fo_switching.", FO_COMMON));
            for planner in ["supervisor[].dispatch.", "supervisor[].fo_switching.milp."] {
                v.extend(leak(planner, WEIGHTS));
                v.extend(leak(planner, MODEL_FACTORS));
                v.extend(leak(planner, PLANNER_MODELS));
            }
            v
        }
        Doc::Sweep => {
            let mut v = SWEEP.to_vec();
            v.extend(leak("model_factors.", MODEL_FACTORS));
            v
        }
        Doc::Benchmark => BENCHMARK.to_vec(),
        Doc::Calibration => {
            let mut v = leak("factors.", MODEL_FACTORS);
            v.extend_from_slice(CALIBRATION);
            v
        }
        Doc::PvWatts => PVWATTS.to_vec(),
        Doc::WindSystem => {
            let mut v = WIND_SYSTEM_OWN.to_vec();
            v.extend(leak("wake.", WAKE));
            v
        }
        Doc::Battery => BATTERY.to_vec(),
        Doc::Observation => OBSERVATION.to_vec(),
        Doc::State => STATE.to_vec(),
    }
}

/// The kinds of document whose fields are declared here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Doc {
    /// A scenario file.
    Scenario,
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
    /// `hwb decide`'s state, keyed by supervisor kind.
    State,
}

impl Doc {
    /// Every kind, in the order the documentation lists them.
    pub const ALL: [Doc; 9] = [
        Doc::Scenario,
        Doc::Sweep,
        Doc::Benchmark,
        Doc::Calibration,
        Doc::WindSystem,
        Doc::PvWatts,
        Doc::Battery,
        Doc::Observation,
        Doc::State,
    ];

    /// A heading for the documentation.
    pub fn title(self) -> &'static str {
        match self {
            Doc::Scenario => "scenario files",
            Doc::Sweep => "sweep files",
            Doc::Benchmark => "benchmark files",
            Doc::Calibration => "calibration files (`hwb calibrate`)",
            Doc::PvWatts => "`hwb plant solar` system files",
            Doc::WindSystem => "`hwb plant wind` system files",
            Doc::Battery => "`hwb plant battery` system files",
            Doc::Observation => "`hwb decide --observation`",
            Doc::State => "`hwb decide --state` (by supervisor kind)",
        }
    }

    /// The declared limits of this kind.
    pub fn limits(self) -> &'static [Limit] {
        use std::sync::OnceLock;
        static TABLES: [OnceLock<Vec<Limit>>; 9] = [const { OnceLock::new() }; 9];
        let i = Doc::ALL.iter().position(|d| *d == self).unwrap_or(0);
        TABLES[i].get_or_init(|| table(self))
    }

    /// The limit of normalized key `key`, if declared.
    pub fn find(self, key: &str) -> Option<&'static Limit> {
        self.limits().iter().find(|l| l.key == key)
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
fn check_number(doc: Doc, path: &KeyPath, v: f64) -> Result<()> {
    let limit = doc.find(&path.norm).or_else(|| doc.find(&path.last_index));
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

fn walk_toml(doc: Doc, v: &toml::Value, path: &KeyPath) -> Result<()> {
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

fn walk_json(doc: Doc, v: &serde_json::Value, path: &KeyPath) -> Result<()> {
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
pub fn check_toml(doc: Doc, table: &toml::Table) -> Result<()> {
    check_toml_at(doc, table, "", "")
}

/// [`check_toml`] for a table found at `norm_prefix` (`supervisor[].fo`) of a document of
/// kind `doc`, its errors naming keys after `real_prefix`.
pub fn check_toml_at(
    doc: Doc,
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
pub fn check_serialized<T: serde::Serialize>(doc: Doc, value: &T, norm_prefix: &str) -> Result<()> {
    let v = toml::Value::try_from(value)
        .map_err(|e| Error::internal(format!("cannot check {norm_prefix}: {e}")))?;
    match v {
        toml::Value::Table(t) => check_toml_at(doc, &t, norm_prefix, ""),
        other => walk_toml(doc, &other, &root(norm_prefix, "")),
    }
}

/// Checks a JSON document of kind `doc` (observation, state) against the declared ranges,
/// looked up under `norm_prefix`.
pub fn check_json(doc: Doc, value: &serde_json::Value, norm_prefix: &str) -> Result<()> {
    walk_json(doc, value, &root(norm_prefix, ""))
}

/// Every numeric leaf of `value` (a serialized, fully defaulted document) whose key has no
/// declared range: empty when the table covers the format (a test of every shipped file).
pub fn undeclared(doc: Doc, value: &serde_json::Value) -> Vec<String> {
    fn go(doc: Doc, v: &serde_json::Value, path: &KeyPath, out: &mut Vec<String>) {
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

/// The declared ranges as Markdown (what `hwb ranges` prints and the README shows).
pub fn markdown() -> String {
    let mut s = String::new();
    for doc in Doc::ALL {
        s.push_str(&format!(
            "\n**{}**\n\n| key | range |\n|---|---|\n",
            doc.title()
        ));
        for l in doc.limits() {
            s.push_str(&format!("| `{}` | {} |\n", l.key, l.describe()));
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
        for doc in Doc::ALL {
            let mut keys: Vec<&str> = doc.limits().iter().map(|l| l.key).collect();
            let n = keys.len();
            keys.sort();
            keys.dedup();
            assert_eq!(keys.len(), n, "{doc:?} declares a key twice");
            for l in doc.limits() {
                assert!(
                    l.lo <= l.hi && l.lo.is_finite() && l.hi.is_finite(),
                    "{l:?}"
                );
            }
        }
    }

    #[test]
    fn values_are_checked_with_real_indices() {
        let t: toml::Table = toml::from_str(
            "[[supervisor]]\nname = \"a\"\n[[supervisor]]\nname = \"b\"\n[supervisor.fo]\neta = -1\n",
        )
        .unwrap();
        let e = check_toml(Doc::Scenario, &t).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("supervisor[1].fo.eta"));
        assert_eq!(e.kind, ErrorKind::OutOfRange);
        let t: toml::Table = toml::from_str("[time]\ndt_s = nan\n").unwrap();
        let e = check_toml(Doc::Scenario, &t).unwrap_err();
        assert_eq!(
            (e.kind, e.field.as_deref()),
            (ErrorKind::NonFinite, Some("time.dt_s"))
        );
        let t: toml::Table =
            toml::from_str("[demand.rega]\nbase_profile_kw = [[0, 5], [10, -5]]\n").unwrap();
        let e = check_toml(Doc::Scenario, &t).unwrap_err();
        assert_eq!(
            e.field.as_deref(),
            Some("demand.rega.base_profile_kw[1][1]")
        );
        let t: toml::Table = toml::from_str("name = \"a\\u0000b\"\n").unwrap();
        assert!(check_toml(Doc::Scenario, &t).is_err());
        let t: toml::Table = toml::from_str("charge_rate_kw = 1e300\n").unwrap();
        let e = check_toml(Doc::Battery, &t).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("charge_rate_kw"));
    }

    #[test]
    fn the_documentation_lists_every_kind() {
        let md = markdown();
        for doc in Doc::ALL {
            assert!(md.contains(doc.title()));
        }
        assert!(md.contains("| `time.dt_s` | [0.001, 3600] s |"), "{md}");
    }
}
