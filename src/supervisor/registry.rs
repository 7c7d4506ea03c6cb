//! The one list of supervisor kinds. A scenario's `[[supervisor]]` entry names its kind by its
//! table (`[supervisor.fo]`); this registry is the only place that knows which tables exist:
//! it reads the table into the kind's parameters, validates them, builds the supervisor, says
//! whether the kind reads forecasts, what its decisions and solves cost the budget, gives an
//! example table for the property tests, and lists the kinds in error messages.
//!
//! Adding a supervisor: write its file (the parameter struct with `Deserialize` and
//! `deny_unknown_fields`, an `impl KindParams` for it, and the `Supervisor` itself), and add
//! one [`Kind`] to [`KINDS`]. Sweeps, forecast studies, `decide`, the budget and the property
//! tests ask the registry, so they pick the kind up with no other change.

#[path = "hold.rs"]
pub mod hold;

use super::Supervisor;
use crate::config::{ScenarioSpec, SupervisorEntry};
use crate::error::{Error, ErrorKind, Result};

/// Work of one dispatch LP period (≈ 38 µs in HiGHS here at 288 periods), in the budget's
/// component-steps; beyond [`LP_LINEAR_PERIODS`] a solve grows as periods^1.5 (measured:
/// 43 200 periods, 8.9 s).
pub const LP_PERIOD_WORK: f64 = 1_000.0;
/// LP size up to which its solve time is about linear in its periods.
pub const LP_LINEAR_PERIODS: f64 = 1_000.0;
/// Work of one mode-MILP period (conservative: the first version took 0.3–1 ms a period at 60
/// binary intervals; the default 20-period horizon takes ~0.2 ms a period).
pub const MILP_INTERVAL_WORK: f64 = 30_000.0;
/// Work of a `no_simultaneous` dispatch MILP period at [`MILP_REFERENCE_PERIODS`] (260 ms
/// measured for 288); MILPs grow as periods^1.8.
pub const MILP_PERIOD_WORK: f64 = 30_000.0;
/// Size at which [`MILP_PERIOD_WORK`] was measured.
pub const MILP_REFERENCE_PERIODS: f64 = 288.0;
/// Bytes of a planner's LP per period (variables, rows, HiGHS's copies; 3.16 GB measured for
/// 450 000 periods).
pub const LP_BYTES_PER_PERIOD: f64 = 8_000.0;
/// Work per decision of the rule (a few operations).
pub const DECISION_WORK_RULE: f64 = 1.0;
/// Work per decision of FO on the dense QP (0.25–0.5 µs).
pub const DECISION_WORK_FO_DENSE: f64 = 20.0;
/// Work per decision of FO on Clarabel (≈ 27 µs).
pub const DECISION_WORK_FO_CLARABEL: f64 = 1_000.0;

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
            decision_work: DECISION_WORK_RULE,
            solves: Vec::new(),
            lookahead_s: Some(0.0),
            lookahead_key: "",
            forecast_issues: 0.0,
        }
    }
}

/// What every kind's parameters answer; implemented in each kind's own file.
pub trait KindParams: std::fmt::Debug + Send + Sync {
    /// The rules between the kind's fields and with the scenario (`dt_s`, the plant); field
    /// names relative to the kind's table. (Single-field ranges are `crate::limits`'s.)
    fn validate(&self, spec: &ScenarioSpec) -> Result<()>;
    /// A supervisor of this kind called `name`.
    fn build(&self, name: &str) -> Box<dyn Supervisor>;
    /// Its cost in a run of `spec`, for the resource budget.
    fn cost(&self, spec: &ScenarioSpec) -> KindCost;
}

/// A kind: its table's name, whether it reads forecasts, how its table is read, and an
/// example table (for the property tests: valid on any plant).
#[derive(Debug)]
pub struct Kind {
    /// The table name (`fo` for `[supervisor.fo]`).
    pub name: &'static str,
    /// Whether the kind plans on forecasts (sweeps give it forecast axes, forecast studies
    /// run it down the forecast rungs).
    pub reads_forecasts: bool,
    /// Reads an entry's table into the kind's parameters.
    pub parse: fn(&SupervisorEntry) -> Result<Box<dyn KindParams>>,
    /// A valid table body for tests (`mode = "charging"` …).
    pub example: &'static str,
    /// Where the kind's forecast-to-power model factors live, as (dotted key relative to the
    /// kind table, factor) — what `hwb calibrate` fits and a benchmark sets.
    pub model_factors: &'static [(&'static str, &'static str)],
}

/// The model factors a planner or selector multiplies its forecast-to-power models by: the
/// wake-free wind model's farm efficiency and the PV model's derate.
pub const MODEL_FACTORS: [&str; 2] = ["wind_efficiency", "solar_derate"];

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

/// Reads the kind table of `e` as `T`.
fn parse<T: KindParams + serde::de::DeserializeOwned + 'static>(
    e: &SupervisorEntry,
) -> Result<Box<dyn KindParams>> {
    Ok(Box::new(e.params::<T>()?))
}

/// Every supervisor kind.
pub static KINDS: &[Kind] = &[
    Kind {
        name: "rule_based",
        reads_forecasts: false,
        parse: parse::<crate::config::RuleParams>,
        example: "",
        model_factors: &[],
    },
    Kind {
        name: "fo",
        reads_forecasts: false,
        parse: parse::<crate::config::FoParams>,
        example: "mode = \"charging\"\nqr = 0.3\nqb = 10.0\n",
        model_factors: &[
            ("wind_efficiency", "wind_efficiency"),
            ("solar_derate", "solar_derate"),
        ],
    },
    Kind {
        name: "dispatch",
        reads_forecasts: true,
        parse: parse::<crate::config::DispatchParams>,
        example: "period_s = 60.0\n",
        model_factors: &[
            ("wind_efficiency", "wind_efficiency"),
            ("solar_derate", "solar_derate"),
        ],
    },
    Kind {
        name: "hold",
        reads_forecasts: false,
        parse: parse::<hold::HoldParams>,
        example: "",
        model_factors: &[],
    },
    Kind {
        name: "fo_switching",
        reads_forecasts: true,
        parse: parse::<crate::config::FoSwitchingParams>,
        example: "qr = 0.3\nqb_charging = 10.0\nqb_discharging = 10.0\n",
        model_factors: &[
            ("wind_efficiency", "wind_efficiency"),
            ("solar_derate", "solar_derate"),
            ("milp.wind_efficiency", "wind_efficiency"),
            ("milp.solar_derate", "solar_derate"),
            ("hysteresis.wind_efficiency", "wind_efficiency"),
        ],
    },
];

/// The kinds as the tables a user writes (`[supervisor.rule_based], [supervisor.fo], …`).
pub fn table_names() -> String {
    KINDS
        .iter()
        .map(|k| format!("[supervisor.{}]", k.name))
        .collect::<Vec<_>>()
        .join(", ")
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
    let k = KINDS.iter().find(|k| k.name == name).ok_or_else(|| {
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

/// `entry`'s cost in a run of `spec` (the default, a rule's, for an unreadable entry: the
/// scenario's validation has refused it already).
pub fn cost(entry: &SupervisorEntry, spec: &ScenarioSpec) -> KindCost {
    params(entry).map_or_else(|_| KindCost::default(), |p| p.cost(spec))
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
}
