//! The one list of supervisor kinds. A scenario's `[[supervisor]]` entry names its kind by its
//! table (`[supervisor.fo]`); this registry is the only place that knows which tables exist.
//! Everything else about a kind lives in the kind's own folder, `src/supervisor/<kind>/`: its
//! parameters and their declared ranges, its rules between fields, how it is built, what it
//! costs the resource budget, what a tuner may change, its saved state's ranges, and the
//! [`Kind`] that hands all of it to the registry.
//!
//! Adding a supervisor: a folder with the parameter struct (`Deserialize` with
//! `deny_unknown_fields`) and its ranges, an `impl KindParams`, the `Supervisor` itself and a
//! `pub static KIND: Kind`; then one line in [`super::KINDS`]. Scenario validation, sweeps, forecast
//! studies, `decide`, the budget, `hwb ranges` and the property tests ask the registry, so they
//! pick the kind up with no other change (a unit test adds a kind this way: `probe`).

use super::{KINDS, Supervisor};
use crate::config::{ScenarioSpec, SupervisorEntry};
use crate::error::{Error, ErrorKind, Result};
use crate::limits::{Limit, Ranges};

/// Work per decision of a kind that computes a few operations (a rule, a plan played back), in
/// the budget's component-steps.
pub const DECISION_WORK_SIMPLE: f64 = 1.0;

/// One solve a planning kind makes repeatedly, for the budget.
#[derive(Debug, Clone, PartialEq)]
pub struct Solves {
    /// How many solves the run makes.
    pub count: f64,
    /// Work of one, component-steps.
    pub work: f64,
    /// Memory of its model, bytes.
    pub memory_bytes: f64,
    /// What it is (`LP of 288 periods`).
    pub what: String,
    /// The keys of the kind's table that set it (`horizon_s`, …).
    pub keys: Vec<&'static str>,
}

/// What a kind costs a run of `spec`, by the kind's own account.
#[derive(Debug, Clone, PartialEq)]
pub struct KindCost {
    /// Work of one decision, component-steps.
    pub decision_work: f64,
    /// Its repeated solves (planners).
    pub solves: Vec<Solves>,
    /// How far ahead it reads its forecast, s (`None`: to the run's end), and the key that
    /// sets it; `Some(0)` for feedback kinds.
    pub lookahead_s: Option<f64>,
    /// The key of the look-ahead.
    pub lookahead_key: &'static str,
    /// Forecast issues over the run (re-plans) — a noisy forecast draws a path per issue.
    pub forecast_issues: f64,
}

impl Default for KindCost {
    fn default() -> Self {
        KindCost {
            decision_work: DECISION_WORK_SIMPLE,
            solves: Vec::new(),
            lookahead_s: Some(0.0),
            lookahead_key: "",
            forecast_issues: 0.0,
        }
    }
}

/// How a tuner samples a dimension of a search space.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Uniformly between the ends.
    Linear,
    /// Uniformly in the logarithm (gains and weights spanning decades); both ends > 0.
    Log,
}

/// One parameter a tuner may change: a key of the kind's table (dotted for nested tables,
/// `milp.switch_penalty`) and the interval searched, inside the key's declared range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dim {
    /// The key, relative to the kind's table.
    pub key: &'static str,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Linear or logarithmic.
    pub scale: Scale,
}

/// A dimension of a search space.
pub const fn dim(key: &'static str, lo: f64, hi: f64, scale: Scale) -> Dim {
    Dim { key, lo, hi, scale }
}

/// A kind's parameters as JSON, every default filled in (what the declared ranges must cover:
/// a test of every shipped scenario). Implemented for every serializable type.
pub trait Serialized {
    /// The value as JSON (`null` if it cannot be serialized).
    fn serialized(&self) -> serde_json::Value;
}

impl<T: serde::Serialize> Serialized for T {
    fn serialized(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}

/// What every kind's parameters answer; implemented in each kind's own folder.
pub trait KindParams: Serialized + std::fmt::Debug + Send + Sync {
    /// The rules between the kind's fields and with the scenario (`dt_s`, the plant); field
    /// names relative to the kind's table. (Single-field ranges are the kind's [`Kind::ranges`],
    /// checked before the table is read.)
    fn validate(&self, spec: &ScenarioSpec) -> Result<()>;
    /// A supervisor of this kind called `name`.
    fn build(&self, name: &str) -> Box<dyn Supervisor>;
    /// Its cost in a run of `spec`, for the resource budget.
    fn cost(&self, spec: &ScenarioSpec) -> KindCost;
    /// What a tuner may change (empty: nothing to tune).
    fn search_space(&self) -> &'static [Dim] {
        &[]
    }
    /// Whether a candidate — the values of [`KindParams::search_space`], in its order — may
    /// run: the rules between dimensions (FO's discrete stability limit). `period_s` is the
    /// entry's supervisory period. The reason on refusal.
    fn admits(&self, _candidate: &[f64], _period_s: f64) -> std::result::Result<(), String> {
        Ok(())
    }
}

/// When a kind runs without a reference: a test of its table as written, and the condition in
/// words for the error that names it (`variant = "generic"`).
#[derive(Debug)]
pub struct WithoutReference {
    /// The condition, as a user writes it.
    pub when: &'static str,
    /// Whether `table` meets it.
    pub test: fn(&toml::Table) -> bool,
}

/// A kind: its table's name and everything the registry asks of it.
#[derive(Debug)]
pub struct Kind {
    /// The table name (`fo` for `[supervisor.fo]`).
    pub name: &'static str,
    /// Whether the kind plans on forecasts (sweeps give it forecast axes, forecast studies
    /// run it down the forecast rungs).
    pub reads_forecasts: bool,
    /// Reads an entry's table into the kind's parameters.
    pub parse: fn(&SupervisorEntry) -> Result<Box<dyn KindParams>>,
    /// When an entry of this kind runs without a reference (no demand and no interconnect
    /// limit), as hycon's Generic rules do; `None` for a kind that always needs one.
    pub without_reference: Option<WithoutReference>,
    /// A valid table body for tests (`mode = "charging"` …).
    pub example: &'static str,
    /// The declared ranges of the table's numeric keys, as groups `(prefix, limits)` relative
    /// to the table (`("milp.", …)` for a nested table); checked before the table is read.
    pub ranges: &'static [(&'static str, &'static [Limit])],
    /// The declared ranges of the kind's saved state (`hwb decide --state`).
    pub state_ranges: &'static [Limit],
    /// Where the kind's forecast-to-power model factors live, as (dotted key relative to the
    /// kind table, factor) — what `hwb calibrate` fits and a benchmark sets.
    pub model_factors: &'static [(&'static str, &'static str)],
}

impl Kind {
    /// The ranges of the kind's table, keys relative to it.
    pub fn table_ranges(&self) -> Ranges {
        Ranges::of(self.ranges)
    }
}

/// The model factors a planner or selector multiplies its forecast-to-power models by: the
/// wake-free wind model's farm efficiency and the PV model's derate.
pub const MODEL_FACTORS: [&str; 2] = ["wind_efficiency", "solar_derate"];

/// Reads the kind table of `e` as `T` (the `parse` of most kinds).
pub fn parse<T: KindParams + serde::de::DeserializeOwned + 'static>(
    e: &SupervisorEntry,
) -> Result<Box<dyn KindParams>> {
    Ok(Box::new(e.params::<T>()?))
}

/// Sets `factors` (a subset of [`MODEL_FACTORS`]) in a `[[supervisor]]` entry's kind table
/// wherever its kind has them; an entry of an unknown kind is left alone (its own validation
/// names it).
pub fn set_model_factors(
    entry: &mut toml::Table,
    factors: &std::collections::BTreeMap<String, f64>,
) -> std::result::Result<(), String> {
    if factors.is_empty() {
        return Ok(());
    }
    for kind in KINDS {
        let Some(table) = entry.get_mut(kind.name).and_then(|t| t.as_table_mut()) else {
            continue;
        };
        for (key, factor) in kind.model_factors {
            let Some(v) = factors.get(*factor) else {
                continue;
            };
            let mut cur: &mut toml::Table = table;
            let mut parts: Vec<&str> = key.split('.').collect();
            let leaf = parts.pop().unwrap_or_default();
            for p in parts {
                cur = cur
                    .entry(p)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                    .ok_or_else(|| format!("`{}.{p}` is not a table", kind.name))?;
            }
            cur.insert(leaf.into(), toml::Value::Float(*v));
        }
    }
    Ok(())
}

/// The kinds as the tables a user writes (`[supervisor.rule_based], [supervisor.fo], …`).
pub fn table_names() -> String {
    KINDS
        .iter()
        .map(|k| format!("[supervisor.{}]", k.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The kind called `name`, if there is one.
pub fn find(name: &str) -> Option<&'static Kind> {
    KINDS.iter().copied().find(|k| k.name == name)
}

/// The kind of `entry`: exactly one known kind table. Errors name the key relative to the
/// entry (`name` for a missing or second table, the unknown table's own name).
pub fn kind(entry: &SupervisorEntry) -> Result<&'static Kind> {
    if entry.kinds.len() != 1 {
        return Err(Error::new(
            ErrorKind::MissingKey,
            format!(
                "supervisor `{}` needs exactly one kind table ({}), found {}",
                entry.name,
                table_names(),
                entry.kinds.len()
            ),
        )
        .with_field("name"));
    }
    let name = entry.kind_name();
    let k = find(name).ok_or_else(|| {
        Error::new(
            ErrorKind::UnknownKey,
            format!(
                "unknown supervisor kind `{name}`, expected one of {}",
                table_names()
            ),
        )
        .with_field(name)
    })?;
    if entry.kind_table().is_none() {
        return Err(Error::new(ErrorKind::WrongType, "must be a table").with_field(name));
    }
    Ok(k)
}

/// The parameters of `entry`, read from its table.
pub fn params(entry: &SupervisorEntry) -> Result<Box<dyn KindParams>> {
    (kind(entry)?.parse)(entry)
}

/// Reads and validates `entry` of `spec`; field names relative to the entry.
pub fn validate(entry: &SupervisorEntry, spec: &ScenarioSpec) -> Result<()> {
    let p = params(entry)?;
    p.validate(spec).map_err(|mut e| {
        let table = entry.kind_name();
        e.field = Some(match e.field.take() {
            Some(f) if f.starts_with(&format!("{table}.")) => f,
            Some(f) => format!("{table}.{f}"),
            None => table.to_string(),
        });
        e
    })
}

/// The supervisor `entry` describes.
pub fn build(entry: &SupervisorEntry) -> Result<Box<dyn Supervisor>> {
    Ok(params(entry)?.build(&entry.name))
}

/// Whether `entry`'s kind plans on forecasts (false for an entry without a known kind).
pub fn reads_forecasts(entry: &SupervisorEntry) -> bool {
    kind(entry).is_ok_and(|k| k.reads_forecasts)
}

/// Refuses `entry` in a scenario without a reference (no demand and no interconnect limit)
/// unless its kind runs without one; the error names the entry's `name` and the kinds that
/// may. An entry without a known kind passes (its own validation names it).
pub fn require_reference(entry: &SupervisorEntry) -> Result<()> {
    let Ok(k) = kind(entry) else {
        return Ok(());
    };
    let runs = match (&k.without_reference, entry.kind_table()) {
        (Some(w), Some(t)) => (w.test)(t),
        _ => false,
    };
    if runs {
        return Ok(());
    }
    Err(Error::new(
        ErrorKind::MissingKey,
        format!(
            "no [demand] and no [plant] interconnect_limit_kw: supervisor `{}` needs a \
             reference ({})",
            entry.name,
            without_reference_hint()
        ),
    )
    .with_field("name"))
}

/// Which kinds run without a reference, for the errors that refuse one that does not (`only
/// [supervisor.rule_based] with variant = "generic" runs without one`).
pub fn without_reference_hint() -> String {
    let may: Vec<String> = KINDS
        .iter()
        .filter_map(|k| {
            let w = k.without_reference.as_ref()?;
            Some(format!("[supervisor.{}] with {}", k.name, w.when))
        })
        .collect();
    format!("only {} runs without one", may.join(" or "))
}

/// `entry`'s cost in a run of `spec` (the default, a rule's, for an unreadable entry: the
/// scenario's validation has refused it already).
pub fn cost(entry: &SupervisorEntry, spec: &ScenarioSpec) -> KindCost {
    params(entry).map_or_else(|_| KindCost::default(), |p| p.cost(spec))
}

/// The declared ranges of a scenario file: its own keys and every kind's table under
/// `supervisor[].<kind>.`.
pub fn scenario_ranges() -> &'static Ranges {
    static RANGES: std::sync::OnceLock<Ranges> = std::sync::OnceLock::new();
    RANGES.get_or_init(|| {
        KINDS
            .iter()
            .fold(crate::limits::scenario_base().clone(), |r, k| {
                r.with_groups(&format!("supervisor[].{}.", k.name), k.ranges)
            })
    })
}

/// The declared ranges of a saved state of kind `name` (`hwb decide --state`), keys relative
/// to the state; empty for a kind without one.
pub fn state_ranges(name: &str) -> Ranges {
    find(name).map_or_else(Ranges::default, |k| Ranges::of(&[("", k.state_ranges)]))
}

/// Every kind's state ranges under `<kind>.`, for the documentation.
pub fn all_state_ranges() -> Ranges {
    KINDS.iter().fold(Ranges::default(), |r, k| {
        r.with(&format!("{}.", k.name), k.state_ranges)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_parses_its_example_and_names_are_unique() {
        let mut names: Vec<&str> = KINDS.iter().map(|k| k.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), KINDS.len());
        for k in KINDS {
            let text = format!("name = \"x\"\n[{}]\n{}", k.name, k.example);
            let e: SupervisorEntry = toml::from_str(&text).unwrap();
            assert_eq!(kind(&e).unwrap().name, k.name);
            params(&e).unwrap();
        }
    }

    #[test]
    fn a_missing_second_or_unknown_table_is_named() {
        let e: SupervisorEntry = toml::from_str("name = \"x\"\n").unwrap();
        assert_eq!(kind(&e).unwrap_err().kind, ErrorKind::MissingKey);
        let e: SupervisorEntry = toml::from_str(
            "name = \"x\"\n[fo]\nmode = \"charging\"\nqr = 1\nqb = 1\n[rule_based]\n",
        )
        .unwrap();
        assert!(kind(&e).unwrap_err().message.contains("found 2"));
        let e: SupervisorEntry = toml::from_str("name = \"x\"\n[fuzzy]\n").unwrap();
        let err = kind(&e).unwrap_err();
        assert_eq!(
            (err.kind, err.field.as_deref()),
            (ErrorKind::UnknownKey, Some("fuzzy"))
        );
        assert!(err.message.contains("[supervisor.fo_switching]"), "{err}");
    }

    #[test]
    fn every_key_of_every_kind_is_declared_once() {
        let mut keys: Vec<String> = scenario_ranges().rows().map(|(k, _)| k).collect();
        let n = keys.len();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), n, "a scenario key is declared twice");
        for k in KINDS {
            for (key, l) in k.table_ranges().rows() {
                assert!(l.lo <= l.hi && l.lo.is_finite(), "{}.{key}", k.name);
            }
        }
    }

    #[test]
    fn every_search_space_lies_inside_the_declared_ranges() {
        for k in KINDS {
            let text = format!("name = \"x\"\n[{}]\n{}", k.name, k.example);
            let e: SupervisorEntry = toml::from_str(&text).unwrap();
            let p = params(&e).unwrap();
            let ranges = k.table_ranges();
            for d in p.search_space() {
                let l = ranges
                    .find(d.key)
                    .unwrap_or_else(|| panic!("{}: `{}` has no declared range", k.name, d.key));
                assert!(d.lo < d.hi, "{}.{}", k.name, d.key);
                assert!(
                    l.contains(d.lo) && l.contains(d.hi),
                    "{}.{}: [{}, {}] is not inside {}",
                    k.name,
                    d.key,
                    d.lo,
                    d.hi,
                    l.describe()
                );
                assert!(
                    d.scale == Scale::Linear || d.lo > 0.0,
                    "{}.{}",
                    k.name,
                    d.key
                );
            }
        }
    }
}
