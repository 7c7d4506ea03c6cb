//! The scenario file format: serde structs mirroring the TOML, with `deny_unknown_fields`.
//! (Part of `crate::config`, which depends on nothing above `error` and `limits`.)
//!
//! Variants are chosen by sub-table name (`[demand.rega]`, `[inputs.wind.hycon_csv]`,
//! `[supervisor.rule_based]`) rather than by a `kind = ...` key: the TOML parser then keeps the
//! position of every key, so an error names the exact line and field.

use super::{BatterySpec, DemandSpec, InputsSpec, SolarSpec, WindSpec};
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Scenario name; defaults to the file stem.
    pub name: Option<String>,
    /// One-line description shown by `hwb scenarios`.
    #[serde(default)]
    pub description: String,
    /// Timing of the run.
    pub time: TimeSpec,
    /// Wind farm; absent means no wind.
    pub wind: Option<WindSpec>,
    /// Solar farm; absent means no solar.
    pub solar: Option<SolarSpec>,
    /// Battery; absent means no battery.
    pub battery: Option<BatterySpec>,
    /// The plant as a whole (`[plant]`): its point of interconnection.
    #[serde(default)]
    pub plant: PlantSpec,
    /// Weather inputs.
    #[serde(default)]
    pub inputs: InputsSpec,
    /// The plant's power demand (reference); absent = none.
    #[serde(default)]
    pub demand: DemandSpec,
    /// Supervisors to run, each on the same plant, weather and demand.
    #[serde(default)]
    pub supervisor: Vec<SupervisorEntry>,
    /// Output options.
    #[serde(default)]
    pub output: OutputSpec,
    /// Sensor faults injected into the supervisors' measurements (`[[measurement_fault]]`),
    /// for robustness studies; the plant itself is not affected.
    #[serde(default)]
    pub measurement_fault: Vec<MeasurementFault>,
    /// Overrides of the resource budget's caps ([`crate::budget`]).
    #[serde(default)]
    pub budget: BudgetSpec,
}

/// The plant as a whole (`[plant]`, Hercules' `plant` section).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Export limit at the point of interconnection, kW; absent = none (Hercules' -1).
    pub interconnect_limit_kw: Option<f64>,
    /// Whether the plant clips its export at the limit (a breaker or plant controller: solar
    /// then wind are cut, the clipped energy counted as curtailment); default false: the export
    /// above the limit is only reported.
    #[serde(default)]
    pub enforce: bool,
    /// A time-varying export limit from a file (hycon's `dynamic_interconnect_limit`: a grid
    /// operator's schedule); the limit in force is the lower of it and `interconnect_limit_kw`.
    pub dynamic_limit: Option<DynamicLimitSpec>,
}

/// A time-varying export limit read from a CSV (`[plant.dynamic_limit]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicLimitSpec {
    /// File path, relative to the scenario.
    pub path: std::path::PathBuf,
    /// Time column name (default `time_utc`).
    #[serde(default = "limit_time_name")]
    pub time_column: String,
    /// Limit column name, kW (default `interconnect_limit_kw`).
    #[serde(default = "limit_column_name")]
    pub limit_column: String,
    /// Times are ISO stamps (`iso`) or seconds after `anchor_utc` (`seconds`).
    #[serde(default)]
    pub time_format: crate::config::FileTimeFormat,
    /// Instant of time 0 for `seconds`, or where the first ISO sample is moved to.
    pub anchor_utc: Option<String>,
    /// How the limit runs between its samples: `hold` (default; each value is in force from
    /// its stamp until the next, as an operator's schedule is) or `linear`.
    #[serde(default)]
    pub interpolation: LimitInterpolation,
}

/// How a dynamic limit runs between the samples of its file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitInterpolation {
    /// Each value from its stamp until the next; the last holds to the run's end.
    #[default]
    Hold,
    /// Linear between samples; the file must cover the run.
    Linear,
}

fn limit_time_name() -> String {
    "time_utc".into()
}
fn limit_column_name() -> String {
    "interconnect_limit_kw".into()
}

/// The scenario's own caps of the resource budget (`[budget]`); absent keys keep the defaults
/// of [`crate::budget`].
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetSpec {
    /// Largest work, component-steps (default [`crate::budget::MAX_WORK`]).
    pub max_work: Option<f64>,
    /// Largest trace output, bytes (default [`crate::budget::MAX_TRACE_BYTES`]).
    pub max_trace_bytes: Option<f64>,
}

/// A measured quantity a supervisor sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasuredField {
    /// Demand, kW.
    DemandKw,
    /// Wind farm output, kW.
    WindKw,
    /// Solar farm output, kW.
    SolarKw,
    /// Battery power, kW.
    BatteryKw,
    /// State of charge.
    Soc,
    /// Wind speed, m/s.
    WindSpeedMps,
    /// Wind direction, deg.
    WindDirDeg,
    /// GHI, W/m2.
    GhiWM2,
    /// DNI, W/m2.
    DniWM2,
    /// DHI, W/m2.
    DhiWM2,
    /// Air temperature, deg C.
    AirTempC,
}

/// What a faulty sensor reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum FaultValue {
    /// Not a number.
    #[serde(rename = "nan")]
    Nan,
    /// +infinity.
    #[serde(rename = "inf")]
    Inf,
    /// -infinity.
    #[serde(rename = "-inf")]
    NegInf,
}

impl FaultValue {
    /// The value.
    pub fn value(self) -> f64 {
        match self {
            FaultValue::Nan => f64::NAN,
            FaultValue::Inf => f64::INFINITY,
            FaultValue::NegInf => f64::NEG_INFINITY,
        }
    }
}

/// One injected sensor fault: `field` reads `value` from `from_s` to `to_s` (s after start).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementFault {
    /// The measurement.
    pub field: MeasuredField,
    /// What it reads.
    pub value: FaultValue,
    /// Start, s after the run's start.
    pub from_s: f64,
    /// End (exclusive), s.
    pub to_s: f64,
}

/// Timing.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Start of the run, ISO-8601 with offset (e.g. `2024-06-24T18:40:00Z`).
    pub start_utc: String,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Plant step, s.
    pub dt_s: f64,
    /// Supervisory period, s: an integer multiple of `dt_s`; set points are held in between.
    pub supervisory_period_s: f64,
    /// Master seed of every random input of the run (wind, demand, forecast error).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Warm-up, s: the metrics start after it (the plant and supervisor run from the start;
    /// figures shade it). Default 0.
    #[serde(default)]
    pub warmup_s: f64,
}

fn default_seed() -> u64 {
    1
}

/// How the farm's set point is shared among turbines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// In proportion to each turbine's available power (meets the farm set point when possible).
    #[default]
    Proportional,
    /// Equal shares (hycon's `WindFarmPowerDistributingController`).
    Equal,
}

/// One supervisor of the scenario: a name, an optional period and forecast, and its kind table
/// (`[supervisor.fo]`, …) kept as written. Which kinds exist, what their tables hold and how they
/// are built is the supervisor registry's business (`crate::supervisor::registry`): this layer
/// knows no kind, so adding one touches its own file and the registry only.
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorEntry {
    /// Name used in outputs (`--supervisor NAME`).
    pub name: String,
    /// Supervisory period override, s (a multiple of `dt_s`).
    pub period_s: Option<f64>,
    /// The forecast the supervisor is given (planners); default perfect.
    pub forecast: Option<super::ForecastSpec>,
    /// The entry's other keys: its kind table by name (exactly one in a valid scenario).
    pub kinds: std::collections::BTreeMap<String, toml::Value>,
}

impl SupervisorEntry {
    /// The name of the entry's kind table (`rule_based`, `fo`, …), when it has exactly one.
    pub fn kind_name(&self) -> &str {
        match self.kinds.len() {
            1 => self.kinds.keys().next().map_or("none", String::as_str),
            _ => "none",
        }
    }

    /// The kind table, when the entry has exactly one and it is a table.
    pub fn kind_table(&self) -> Option<&toml::Table> {
        match self.kinds.len() {
            1 => self.kinds.values().next().and_then(toml::Value::as_table),
            _ => None,
        }
    }

    /// The kind table read as `T`; errors name the key inside the table (`fo.qr`, `fo.milp.x`).
    pub fn params<T: serde::de::DeserializeOwned>(&self) -> crate::error::Result<T> {
        let table = self.kind_table().cloned().unwrap_or_default();
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| super::value_error(&e, self.kind_name()))
    }
}

impl<'de> Deserialize<'de> for SupervisorEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = SupervisorEntry;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [[supervisor]] table")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Self::Value, A::Error> {
                let (mut name, mut period_s, mut forecast) = (None, None, None);
                let mut kinds = std::collections::BTreeMap::new();
                while let Some(k) = m.next_key::<String>()? {
                    match k.as_str() {
                        "name" => name = Some(m.next_value::<String>()?),
                        "period_s" => period_s = Some(m.next_value::<f64>()?),
                        "forecast" => forecast = Some(m.next_value::<super::ForecastSpec>()?),
                        _ => {
                            let v = m.next_value::<toml::Value>()?;
                            kinds.insert(k, v);
                        }
                    }
                }
                Ok(SupervisorEntry {
                    name: name.ok_or_else(|| serde::de::Error::missing_field("name"))?,
                    period_s,
                    forecast,
                    kinds,
                })
            }
        }
        d.deserialize_map(V)
    }
}

impl Serialize for SupervisorEntry {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("name", &self.name)?;
        if let Some(p) = self.period_s {
            m.serialize_entry("period_s", &p)?;
        }
        for (k, v) in &self.kinds {
            m.serialize_entry(k, v)?;
        }
        if let Some(f) = &self.forecast {
            m.serialize_entry("forecast", f)?;
        }
        m.end()
    }
}

/// Output options.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write per-turbine available power and output columns into the trace (default true).
    #[serde(default = "yes")]
    pub per_turbine: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec { per_turbine: true }
    }
}

fn yes() -> bool {
    true
}
