//! The one list of metric definitions: name, unit, direction, format, and where each is shown.
//! The comparison table, `runs.csv`, sweep summaries, benchmark reports, baselines and the
//! Python package read [`METRICS`]; a name outside it is an error, not an empty column.

use super::Metrics;
use crate::error::{Error, ErrorKind, Result};
use serde::Serialize;

/// Which way a metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Better {
    /// Lower is better (errors, energies lost, cycles).
    Lower,
    /// Higher is better (scores, shares within band).
    Higher,
    /// A description of the run, not a verdict (energies delivered, counts of steps).
    Neither,
}

/// How a value is printed in tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// Digits by magnitude: none from 1000, one from 10, three below.
    Auto,
    /// A fixed number of decimals.
    Fixed(usize),
    /// A share 0..1 printed as a percentage with one decimal.
    Percent,
    /// A count, no decimals.
    Count,
}

impl Format {
    /// `v` as a table cell; a missing value (NaN) is a dash.
    pub fn cell(self, v: f64) -> String {
        if v.is_nan() {
            return "–".to_string();
        }
        match self {
            Format::Fixed(d) => format!("{v:.d$}"),
            Format::Percent => format!("{:.1} %", 100.0 * v),
            Format::Count => format!("{v:.0}"),
            Format::Auto if v.abs() >= 1000.0 => format!("{v:.0}"),
            Format::Auto if v.abs() >= 10.0 => format!("{v:.1}"),
            Format::Auto => format!("{v:.3}"),
        }
    }
}

/// Whether and how the comparison table shows a metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Table {
    /// Not a column.
    No,
    /// Always a column, with this header.
    Always(&'static str),
    /// A column with this header only when some row has a value (the export-limit metrics).
    WhenAny(&'static str),
}

/// One metric.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MetricDef {
    /// The name in `metrics.json`, `runs.csv` and reports (`rmse_kw`).
    pub name: &'static str,
    /// Unit (`kW`, `MWh`, `-` for a number without one).
    pub unit: &'static str,
    /// Which way is better.
    pub better: Better,
    /// How tables print it.
    pub format: Format,
    /// The comparison table's column.
    pub table: Table,
    /// A column of a sweep's and a benchmark's `runs.csv`.
    pub runs: bool,
    /// Summarised per group in a sweep's `summary.csv`.
    pub summary: bool,
    /// Compared with paired statistics in a benchmark report.
    pub benchmark: bool,
    /// Held by baselines (deterministic: not a compute time).
    pub baseline: bool,
    /// The value in a run's metrics; NaN when the run has none (no demand, no limit).
    #[serde(skip)]
    pub get: fn(&Metrics) -> f64,
}

/// A missing optional metric as NaN, the workbench's "no value" inside tables.
fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// A definition with no presence anywhere but `metrics.json` (the builder's starting point).
const fn m(
    name: &'static str,
    unit: &'static str,
    better: Better,
    get: fn(&Metrics) -> f64,
) -> MetricDef {
    MetricDef {
        name,
        unit,
        better,
        format: Format::Auto,
        table: Table::No,
        runs: false,
        summary: false,
        benchmark: false,
        baseline: true,
        get,
    }
}

impl MetricDef {
    const fn format(mut self, f: Format) -> Self {
        self.format = f;
        self
    }
    const fn table(mut self, t: Table) -> Self {
        self.table = t;
        self
    }
    const fn runs(mut self) -> Self {
        self.runs = true;
        self
    }
    const fn summary(mut self) -> Self {
        self.summary = true;
        self
    }
    const fn benchmark(mut self) -> Self {
        self.benchmark = true;
        self
    }
    /// Not held by baselines: compute times depend on the machine, the others follow from held
    /// metrics.
    const fn not_held(mut self) -> Self {
        self.baseline = false;
        self
    }
}

use Better::{Higher, Lower, Neither};
use Format::{Count, Fixed, Percent};
use Table::{Always, WhenAny};

/// Every metric, in the order tables and `runs.csv` show them.
pub static METRICS: &[MetricDef] = &[
    m("n_steps", "-", Neither, |x| x.n_steps as f64),
    m("n_decisions", "-", Neither, |x| x.n_decisions as f64),
    m("duration_s", "s", Neither, |x| x.duration_s).not_held(),
    m("mean_demand_kw", "kW", Neither, |x| x.mean_demand_kw),
    m("rmse_kw", "kW", Lower, |x| x.rmse_kw)
        .table(Always("RMSE kW"))
        .runs()
        .summary()
        .benchmark(),
    m("rmse_pct", "%", Lower, |x| x.rmse_pct)
        .table(Always("RMSE %"))
        .runs()
        .not_held(),
    m("mae_kw", "kW", Lower, |x| x.mae_kw)
        .table(Always("MAE kW"))
        .runs(),
    m("mae_pct", "%", Lower, |x| x.mae_pct).not_held(),
    m("max_abs_error_kw", "kW", Lower, |x| x.max_abs_error_kw)
        .table(Always("max|e| kW"))
        .runs(),
    m("max_abs_error_pct", "%", Lower, |x| x.max_abs_error_pct).not_held(),
    m("within_2pct_share", "-", Higher, |x| x.within_2pct_share)
        .format(Percent)
        .table(Always("in ±2 %"))
        .runs(),
    m("shortfall_mwh", "MWh", Lower, |x| x.shortfall_mwh)
        .table(Always("short MWh"))
        .runs()
        .summary()
        .benchmark(),
    m("surplus_mwh", "MWh", Lower, |x| x.surplus_mwh)
        .table(Always("surpl MWh"))
        .runs()
        .benchmark(),
    m("curtailment_mwh", "MWh", Lower, |x| x.curtailment_mwh)
        .table(Always("curt MWh"))
        .runs()
        .summary()
        .benchmark(),
    m("wind_curtailment_mwh", "MWh", Lower, |x| {
        x.wind_curtailment_mwh
    })
    .not_held(),
    m("solar_curtailment_mwh", "MWh", Lower, |x| {
        x.solar_curtailment_mwh
    })
    .not_held(),
    m("demand_mwh", "MWh", Neither, |x| x.demand_mwh).not_held(),
    m("plant_mwh", "MWh", Neither, |x| x.plant_mwh),
    m("wind_mwh", "MWh", Neither, |x| x.wind_mwh),
    m("solar_mwh", "MWh", Neither, |x| x.solar_mwh),
    m("battery_charge_mwh", "MWh", Neither, |x| {
        x.battery_charge_mwh
    })
    .not_held(),
    m("battery_discharge_mwh", "MWh", Neither, |x| {
        x.battery_discharge_mwh
    })
    .not_held(),
    m("battery_throughput_mwh", "MWh", Lower, |x| {
        x.battery_throughput_mwh
    })
    .runs(),
    m("battery_cycles", "-", Lower, |x| x.battery_cycles)
        .format(Fixed(4))
        .table(Always("cycles"))
        .runs()
        .summary()
        .benchmark(),
    m("soc_min", "-", Neither, |x| x.soc_min)
        .format(Fixed(4))
        .table(Always("SOC min"))
        .runs(),
    m("soc_max", "-", Neither, |x| x.soc_max)
        .format(Fixed(4))
        .table(Always("SOC max"))
        .runs(),
    m("soc_final", "-", Neither, |x| x.soc_final).runs(),
    m("soc_violations", "-", Lower, |x| x.soc_violations as f64)
        .format(Count)
        .table(Always("SOC viol"))
        .runs(),
    m("setpoint_violations", "-", Lower, |x| {
        x.setpoint_violations as f64
    })
    .format(Count)
    .table(Always("sp viol"))
    .runs(),
    m("fallbacks", "-", Lower, |x| x.fallbacks as f64)
        .format(Count)
        .table(Always("fallbk"))
        .runs(),
    m("degraded", "-", Lower, |x| x.degraded as f64).format(Count),
    m("mode_switches", "-", Lower, |x| x.mode_switches as f64)
        .format(Count)
        .table(Always("switches"))
        .runs()
        .benchmark(),
    m("bad_measurements", "-", Lower, |x| {
        x.bad_measurements as f64
    })
    .format(Count),
    m("pjm_score", "-", Higher, |x| opt(x.pjm_score))
        .format(Fixed(3))
        .table(Always("PJM"))
        .runs()
        .summary()
        .benchmark(),
    m("pjm_accuracy", "-", Higher, |x| opt(x.pjm_accuracy)),
    m("pjm_delay", "-", Higher, |x| opt(x.pjm_delay)),
    m("pjm_precision", "-", Higher, |x| opt(x.pjm_precision)),
    m("pjm_pass_share", "-", Higher, |x| opt(x.pjm_pass_share)).not_held(),
    m("compute_median_us", "us", Lower, |x| x.compute_median_us)
        .table(Always("med µs"))
        .not_held(),
    m("compute_p99_us", "us", Lower, |x| x.compute_p99_us)
        .table(Always("p99 µs"))
        .not_held(),
    m("compute_max_us", "us", Lower, |x| x.compute_max_us).not_held(),
    m("poi_excess_mwh", "MWh", Lower, |x| opt(x.poi_excess_mwh))
        .format(Fixed(4))
        .table(WhenAny("POI MWh"))
        .runs()
        .summary(),
    m("poi_violation_s", "s", Lower, |x| opt(x.poi_violation_s))
        .format(Fixed(2))
        .table(WhenAny("POI s"))
        .runs(),
];

/// The definition of `name`; an unknown name is an error that lists the known ones.
pub fn find(name: &str) -> Result<&'static MetricDef> {
    METRICS.iter().find(|d| d.name == name).ok_or_else(|| {
        let known: Vec<&str> = METRICS.iter().map(|d| d.name).collect();
        Error::new(
            ErrorKind::InvalidValue,
            format!(
                "unknown metric '{name}'; the metrics are {}",
                known.join(", ")
            ),
        )
    })
}

/// The value of metric `name` in `m` (NaN when the run has none); an unknown name is an error.
pub fn value(m: &Metrics, name: &str) -> Result<f64> {
    Ok((find(name)?.get)(m))
}

/// `name`, checked to be a metric that `selects` picks (a summary's, a benchmark's, a
/// `runs.csv` column) for `what`: a renamed or unselected metric is an error where a report
/// names it, not an empty column.
pub fn require(
    name: &'static str,
    selects: fn(&MetricDef) -> bool,
    what: &str,
) -> Result<&'static str> {
    let d = find(name)?;
    if selects(d) {
        Ok(name)
    } else {
        Err(Error::internal(format!(
            "{what} reads metric `{name}`, which its list does not hold"
        )))
    }
}

/// The metrics of `runs.csv`, in order.
pub fn runs() -> impl Iterator<Item = &'static MetricDef> {
    METRICS.iter().filter(|d| d.runs)
}

/// The metrics a sweep summarises, in order.
pub fn summary() -> impl Iterator<Item = &'static MetricDef> {
    METRICS.iter().filter(|d| d.summary)
}

/// The metrics a benchmark compares, in order.
pub fn benchmark() -> impl Iterator<Item = &'static MetricDef> {
    METRICS.iter().filter(|d| d.benchmark)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run's metrics with every optional one present and every field a distinct value.
    fn full() -> Metrics {
        let mut v = serde_json::to_value(Metrics::default()).unwrap();
        let obj = v.as_object_mut().unwrap();
        for d in METRICS {
            obj.insert(d.name.into(), serde_json::json!(0));
        }
        let mut m: Metrics = serde_json::from_value(v).unwrap();
        m.pjm_base = Some(crate::metrics::pjm::BaseKind::HourlyMean);
        m
    }

    #[test]
    fn every_numeric_field_has_one_definition_and_reads_itself() {
        // The names of the serialized fields (pjm_base is a label, not a number).
        let v = serde_json::to_value(full()).unwrap();
        let fields: Vec<&String> = v.as_object().unwrap().keys().collect();
        let mut names: Vec<&str> = METRICS.iter().map(|d| d.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), METRICS.len(), "a metric is defined twice");
        for f in &fields {
            if f.as_str() == "pjm_base" {
                continue;
            }
            assert!(names.contains(&f.as_str()), "field {f} has no definition");
        }
        assert_eq!(
            fields.len() - 1,
            METRICS.len(),
            "a definition names no field"
        );
        // Each getter reads its own field: set one field to a marker and only that one moves.
        for d in METRICS {
            let mut v = serde_json::to_value(full()).unwrap();
            v[d.name] = serde_json::json!(7);
            let m: Metrics = serde_json::from_value(v).unwrap();
            for e in METRICS {
                let want = if e.name == d.name { 7.0 } else { 0.0 };
                assert_eq!(
                    (e.get)(&m),
                    want,
                    "{} read while {} was set",
                    e.name,
                    d.name
                );
            }
        }
    }

    #[test]
    fn an_unknown_metric_is_an_error_naming_the_known_ones() {
        let e = value(&Metrics::default(), "rmse").unwrap_err().to_string();
        assert!(
            e.contains("unknown metric 'rmse'") && e.contains("rmse_kw"),
            "{e}"
        );
        assert!(value(&Metrics::default(), "rmse_kw").unwrap() == 0.0);
    }

    #[test]
    fn a_report_reading_an_unselected_metric_is_an_error() {
        assert!(require("rmse_kw", |d| d.summary, "the summary").is_ok());
        let e = require("soc_final", |d| d.summary, "the summary").unwrap_err();
        assert!(e.to_string().contains("soc_final"), "{e}");
        assert!(require("rmse", |d| d.runs, "runs.csv").is_err());
    }

    #[test]
    fn cells_print_as_their_format_says() {
        assert_eq!(Format::Auto.cell(1234.5), "1234");
        assert_eq!(Format::Auto.cell(12.34), "12.3");
        assert_eq!(Format::Auto.cell(1.23456), "1.235");
        assert_eq!(Format::Percent.cell(0.1234), "12.3 %");
        assert_eq!(Format::Count.cell(3.0), "3");
        assert_eq!(Format::Fixed(4).cell(0.5), "0.5000");
        assert_eq!(Format::Fixed(2).cell(f64::NAN), "–");
    }
}
