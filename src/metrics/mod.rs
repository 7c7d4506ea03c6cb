//! Run metrics (docs/src/models-metrics.md), accumulated in one streaming pass so a run of any
//! length needs no stored trace (the PJM score keeps only 10-s averages).

pub mod defs;
pub mod pjm;

use crate::error::Result;
use crate::plant::Plant;
use crate::sim::{Observer, Row, RunInfo};
use serde::{Deserialize, Serialize};

/// A tracking metric of a run without a demand: not a number internally, omitted from every
/// output (JSON, CSV, tables) rather than written as NaN.
fn no_demand() -> f64 {
    f64::NAN
}

fn f64_is_nan(x: &f64) -> bool {
    x.is_nan()
}

/// Tolerance band of "time within band": |plant - demand| <= 2 % of demand.
pub const WITHIN_BAND_FRACTION: f64 = 0.02;

/// Metrics of one supervisor's run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Metrics {
    /// Plant steps.
    pub n_steps: u64,
    /// Supervisory decisions.
    pub n_decisions: u64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Mean demand, kW (under an export limit, of the reference min(demand, limit in force)).
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub mean_demand_kw: f64,
    /// Root-mean-square tracking error, kW.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub rmse_kw: f64,
    /// Mean absolute tracking error, kW.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub mae_kw: f64,
    /// Largest absolute tracking error, kW.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub max_abs_error_kw: f64,
    /// RMSE as % of mean demand (under an export limit, of the mean reference; absent when
    /// that is zero).
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub rmse_pct: f64,
    /// MAE as % of mean demand.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub mae_pct: f64,
    /// Max error as % of mean demand.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub max_abs_error_pct: f64,
    /// Share of time with |error| <= 2 % of demand, 0..1.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub within_2pct_share: f64,
    /// Energy demanded but not delivered, MWh.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub shortfall_mwh: f64,
    /// Energy delivered beyond demand, MWh.
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub surplus_mwh: f64,
    /// Available but unused wind and solar energy, MWh.
    pub curtailment_mwh: f64,
    /// Wind curtailment, MWh.
    pub wind_curtailment_mwh: f64,
    /// Solar curtailment, MWh.
    pub solar_curtailment_mwh: f64,
    /// Demand energy, MWh (under an export limit, of the reference min(demand, limit)).
    #[serde(default = "no_demand", skip_serializing_if = "f64_is_nan")]
    pub demand_mwh: f64,
    /// Plant output energy, MWh.
    pub plant_mwh: f64,
    /// Wind energy, MWh.
    pub wind_mwh: f64,
    /// Solar energy, MWh.
    pub solar_mwh: f64,
    /// Energy into the battery (at its terminals), MWh.
    pub battery_charge_mwh: f64,
    /// Energy out of the battery, MWh.
    pub battery_discharge_mwh: f64,
    /// Charge plus discharge, MWh.
    pub battery_throughput_mwh: f64,
    /// Equivalent full cycles: throughput / (2 x energy capacity).
    pub battery_cycles: f64,
    /// Lowest SOC.
    pub soc_min: f64,
    /// Highest SOC.
    pub soc_max: f64,
    /// SOC at the end.
    pub soc_final: f64,
    /// Steps with SOC outside its limits (beyond 1e-9).
    pub soc_violations: u64,
    /// Decisions with a component set point outside the plant's ratings or non-finite.
    pub setpoint_violations: u64,
    /// Decisions with status `Fallback`.
    pub fallbacks: u64,
    /// Decisions with status `Degraded`.
    pub degraded: u64,
    /// Median supervisor wall time per decision, us.
    pub compute_median_us: f64,
    /// 99th percentile supervisor wall time per decision, us.
    pub compute_p99_us: f64,
    /// Largest supervisor wall time per decision, us.
    pub compute_max_us: f64,
    /// Changes of the reported battery mode between decisions (mode-aware supervisors).
    pub mode_switches: u64,
    /// Non-finite measurements replaced at the observation boundary.
    pub bad_measurements: u64,
    /// PJM regulation performance score (mean over hours; [`pjm`]), absent for runs shorter than
    /// one 5-minute window.
    pub pjm_score: Option<f64>,
    /// PJM accuracy score.
    pub pjm_accuracy: Option<f64>,
    /// PJM delay score.
    pub pjm_delay: Option<f64>,
    /// PJM precision score.
    pub pjm_precision: Option<f64>,
    /// Share of scored hours at or above the passing score 0.75.
    pub pjm_pass_share: Option<f64>,
    /// Energy exported above the interconnect limit, MWh (absent without a limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poi_excess_mwh: Option<f64>,
    /// Time with the export above the interconnect limit (beyond 1e-6 kW), s (absent without
    /// a limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poi_violation_s: Option<f64>,
    /// The base point PJM scored the deviation from: the demand generator's own (REG-A) or
    /// the hourly mean ([`pjm::BaseKind`]); absent with the score.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pjm_base: Option<pjm::BaseKind>,
}

impl Metrics {
    /// The deterministic metrics as `(name, value)` pairs (compute times excluded: they depend
    /// on the machine), for baselines and regression comparisons; a run without a demand has
    /// no tracking metrics.
    pub fn deterministic(&self) -> Vec<(&'static str, f64)> {
        defs::METRICS
            .iter()
            .filter(|d| d.baseline)
            .map(|d| (d.name, (d.get)(self)))
            .filter(|(_, v)| !v.is_nan())
            .collect()
    }
}

/// Streaming accumulator of [`Metrics`]; an [`Observer`].
#[derive(Debug, Clone, Default)]
pub struct MetricsAccumulator {
    dt_s: f64,
    energy_kwh: f64,
    soc_lo: f64,
    soc_hi: f64,
    has_battery: bool,
    n: u64,
    decisions: u64,
    sum_sq: f64,
    sum_abs: f64,
    max_abs: f64,
    sum_demand: f64,
    within: u64,
    shortfall_kws: f64,
    surplus_kws: f64,
    wind_curt_kws: f64,
    solar_curt_kws: f64,
    plant_kws: f64,
    wind_kws: f64,
    solar_kws: f64,
    charge_kws: f64,
    discharge_kws: f64,
    soc_min: f64,
    soc_max: f64,
    soc_final: f64,
    soc_violations: u64,
    sp_violations: u64,
    fallbacks: u64,
    degraded: u64,
    compute: TimeHistogram,
    pjm: pjm::PjmBins,
    regulation_base: Option<crate::scenario::RegulationBase>,
    /// Whether the run has a demand (the tracking metrics need one).
    has_reference: bool,
    /// Whether the plant has an interconnect limit, and the export above it, kW s, and steps.
    has_limit: bool,
    poi_excess_kws: f64,
    poi_violations: u64,
    end_s: f64,
    last_mode: Option<crate::supervisor::BatteryMode>,
    mode_switches: u64,
    bad_measurements: u64,
    /// Steps seen, and the warm-up steps not scored.
    seen: u64,
    warmup_steps: u64,
}

/// Decision compute times in log-spaced buckets from 1 ns to about 20 min — 64 per octave, read
/// off the float's exponent and top mantissa bits (no logarithm on the hot path) — so the
/// accumulator's memory does not grow with the run; quantiles are bucket centres (within 0.8 %),
/// the maximum is exact.
#[derive(Debug, Clone, Default)]
struct TimeHistogram {
    counts: Vec<u64>,
    n: u64,
    max_s: f64,
}

impl TimeHistogram {
    /// Mantissa bits kept: 2^6 = 64 buckets per octave.
    const SHIFT: u32 = 52 - 6;
    const BUCKETS: usize = 64 * 41 + 1;

    fn key_of_one() -> u64 {
        1.0f64.to_bits() >> Self::SHIFT
    }

    fn add(&mut self, s: f64) {
        let ns = s * 1e9;
        let b = if ns >= 1.0 {
            ((ns.to_bits() >> Self::SHIFT) - Self::key_of_one() + 1).min(Self::BUCKETS as u64 - 1)
                as usize
        } else {
            0
        };
        if self.counts.len() <= b {
            self.counts.resize(b + 1, 0);
        }
        self.counts[b] += 1;
        self.n += 1;
        if s > self.max_s {
            self.max_s = s;
        }
    }

    /// The `p`-quantile, s (the sample of rank `round((n - 1) p)`); 0 without samples.
    fn quantile_s(&self, p: f64) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let rank = ((self.n - 1) as f64 * p).round() as u64;
        let mut seen = 0;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                if b == 0 {
                    return 0.0;
                }
                let key = Self::key_of_one() + b as u64 - 1;
                let lo = f64::from_bits(key << Self::SHIFT);
                let hi = f64::from_bits((key + 1) << Self::SHIFT);
                return 0.5 * (lo + hi) * 1e-9;
            }
        }
        self.max_s
    }
}

impl MetricsAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        MetricsAccumulator {
            soc_min: f64::INFINITY,
            soc_max: f64::NEG_INFINITY,
            ..Default::default()
        }
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        let n = self.n.max(1) as f64;
        let mean_demand = self.sum_demand / n;
        let pct = |x: f64| {
            // A share of a zero reference (an order to export nothing) is undefined.
            if mean_demand > 0.0 {
                100.0 * x / mean_demand
            } else {
                f64::NAN
            }
        };
        let rmse = (self.sum_sq / n).sqrt();
        let mae = self.sum_abs / n;
        let to_mwh = 1.0 / 3.6e6; // kW s -> MWh
        let throughput = (self.charge_kws + self.discharge_kws) * to_mwh;
        let pjm = self.pjm.score(self.end_s);
        let (soc_min, soc_max) = if self.has_battery && self.n > 0 {
            (self.soc_min, self.soc_max)
        } else {
            (0.0, 0.0)
        };
        let mut m = Metrics {
            n_steps: self.n,
            n_decisions: self.decisions,
            duration_s: self.n as f64 * self.dt_s,
            mean_demand_kw: mean_demand,
            rmse_kw: rmse,
            mae_kw: mae,
            max_abs_error_kw: self.max_abs,
            rmse_pct: pct(rmse),
            mae_pct: pct(mae),
            max_abs_error_pct: pct(self.max_abs),
            within_2pct_share: self.within as f64 / n,
            shortfall_mwh: self.shortfall_kws * to_mwh,
            surplus_mwh: self.surplus_kws * to_mwh,
            curtailment_mwh: (self.wind_curt_kws + self.solar_curt_kws) * to_mwh,
            wind_curtailment_mwh: self.wind_curt_kws * to_mwh,
            solar_curtailment_mwh: self.solar_curt_kws * to_mwh,
            demand_mwh: self.sum_demand * self.dt_s * to_mwh,
            plant_mwh: self.plant_kws * to_mwh,
            wind_mwh: self.wind_kws * to_mwh,
            solar_mwh: self.solar_kws * to_mwh,
            battery_charge_mwh: self.charge_kws * to_mwh,
            battery_discharge_mwh: self.discharge_kws * to_mwh,
            battery_throughput_mwh: throughput,
            battery_cycles: if self.energy_kwh > 0.0 {
                throughput * 1000.0 / (2.0 * self.energy_kwh)
            } else {
                0.0
            },
            soc_min,
            soc_max,
            soc_final: self.soc_final,
            soc_violations: self.soc_violations,
            setpoint_violations: self.sp_violations,
            fallbacks: self.fallbacks,
            degraded: self.degraded,
            compute_median_us: self.compute.quantile_s(0.5) * 1e6,
            compute_p99_us: self.compute.quantile_s(0.99) * 1e6,
            compute_max_us: self.compute.max_s * 1e6,
            mode_switches: self.mode_switches,
            bad_measurements: self.bad_measurements,
            pjm_score: pjm.map(|p| p.score),
            pjm_accuracy: pjm.map(|p| p.accuracy),
            pjm_delay: pjm.map(|p| p.delay),
            pjm_precision: pjm.map(|p| p.precision),
            pjm_pass_share: pjm.map(|p| p.pass_share),
            pjm_base: pjm.map(|_| self.pjm.base_kind()),
            poi_excess_mwh: self.has_limit.then_some(self.poi_excess_kws * to_mwh),
            poi_violation_s: self
                .has_limit
                .then_some(self.poi_violations as f64 * self.dt_s),
        };
        if !self.has_reference {
            // No demand: nothing to track, so no tracking metric (omitted from the outputs).
            for x in [
                &mut m.mean_demand_kw,
                &mut m.rmse_kw,
                &mut m.mae_kw,
                &mut m.max_abs_error_kw,
                &mut m.rmse_pct,
                &mut m.mae_pct,
                &mut m.max_abs_error_pct,
                &mut m.within_2pct_share,
                &mut m.shortfall_mwh,
                &mut m.surplus_mwh,
                &mut m.demand_mwh,
            ] {
                *x = f64::NAN;
            }
            m.pjm_score = None;
            m.pjm_accuracy = None;
            m.pjm_delay = None;
            m.pjm_precision = None;
            m.pjm_pass_share = None;
            m.pjm_base = None;
        }
        m
    }
}

impl Observer for MetricsAccumulator {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        *self = MetricsAccumulator::new();
        self.dt_s = info.dt_s;
        self.regulation_base = info.regulation_base.clone();
        self.has_limit = info.plant.interconnect_limit_kw.is_some() || info.plant.dynamic_limit;
        self.has_reference = info.has_reference;
        self.warmup_steps = u64::try_from(info.warmup_steps).unwrap_or(u64::MAX);
        if let Some(b) = &info.plant.battery {
            self.has_battery = true;
            self.energy_kwh = b.energy_kwh;
            self.soc_lo = b.soc_min;
            self.soc_hi = b.soc_max;
        }
        Ok(())
    }

    fn on_step(&mut self, r: &Row, _plant: &Plant) -> Result<()> {
        self.seen += 1;
        if self.seen <= self.warmup_steps {
            // Warm-up: not scored, but the mode is followed so that a switch is counted only
            // when it happens after it.
            if r.decided
                && let Some(m) = r.decision.diagnostics.mode
            {
                self.last_mode = Some(m);
            }
            return Ok(());
        }
        let dt = self.dt_s;
        let p = &r.plant;
        let e = r.error_kw();
        self.n += 1;
        self.sum_sq += e * e;
        self.sum_abs += e.abs();
        self.max_abs = self.max_abs.max(e.abs());
        // Scored against the reference: the demand, or the export limit in force below it.
        let reference = r.reference_kw();
        self.sum_demand += reference;
        let base = self.regulation_base.as_ref().map(|b| b.at(r.t_s));
        self.pjm.push(r.t_s, reference, p.plant_kw, base);
        self.end_s = r.t_s + dt;
        if e.abs() <= WITHIN_BAND_FRACTION * reference.abs() {
            self.within += 1;
        }
        self.shortfall_kws += (-e).max(0.0) * dt;
        self.surplus_kws += e.max(0.0) * dt;
        self.wind_curt_kws += (p.wind_available_kw - p.wind_kw).max(0.0) * dt;
        self.solar_curt_kws += (p.solar_available_kw - p.solar_kw).max(0.0) * dt;
        self.poi_excess_kws += p.poi_excess_kw * dt;
        self.poi_violations += u64::from(p.poi_excess_kw > 1e-6);
        self.plant_kws += p.plant_kw * dt;
        self.wind_kws += p.wind_kw * dt;
        self.solar_kws += p.solar_kw * dt;
        self.charge_kws += (-p.battery_kw).max(0.0) * dt;
        self.discharge_kws += p.battery_kw.max(0.0) * dt;
        if self.has_battery {
            self.soc_min = self.soc_min.min(p.soc);
            self.soc_max = self.soc_max.max(p.soc);
            if p.soc < self.soc_lo - 1e-9 || p.soc > self.soc_hi + 1e-9 {
                self.soc_violations += 1;
            }
        }
        self.soc_final = p.soc;
        self.bad_measurements += r.bad_measurements as u64;
        if r.decided {
            self.decisions += 1;
            if let Some(m) = r.decision.diagnostics.mode {
                if self.last_mode.is_some_and(|l| l != m) {
                    self.mode_switches += 1;
                }
                self.last_mode = Some(m);
            }
            self.compute.add(r.compute_s);
            if !r.within_bounds {
                self.sp_violations += 1;
            }
            match r.decision.status {
                crate::supervisor::Status::Fallback => self.fallbacks += 1,
                crate::supervisor::Status::Degraded => self.degraded += 1,
                crate::supervisor::Status::Ok => {}
            }
        }
        Ok(())
    }
}

/// A plain-text table of metrics, one row per supervisor: the columns of [`defs::METRICS`]
/// with a [`defs::Table`] header.
pub fn format_table(rows: &[(String, Metrics)]) -> String {
    let name_w = rows
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(10)
        .max(10);
    let columns: Vec<(&defs::MetricDef, &str)> = defs::METRICS
        .iter()
        .filter_map(|d| match d.table {
            defs::Table::No => None,
            defs::Table::Always(h) => Some((d, h)),
            defs::Table::WhenAny(h) => rows
                .iter()
                .any(|(_, m)| !(d.get)(m).is_nan())
                .then_some((d, h)),
        })
        .collect();
    let mut out = format!("{:<name_w$}", "supervisor");
    for (_, h) in &columns {
        out.push_str(&format!(" {h:>10}"));
    }
    out.push('\n');
    for (name, m) in rows {
        out.push_str(&format!("{name:<name_w$}"));
        for (d, _) in &columns {
            let cell = d.format.cell((d.get)(m));
            out.push_str(&format!(" {cell:>10}"));
        }
        out.push('\n');
    }
    out
}

/// Metrics of several supervisors as CSV (one row each, every field).
pub fn to_csv(rows: &[(String, Metrics)]) -> String {
    // Every field of the default, then any optional one a row has (the POI metrics).
    let mut fields: Vec<String> = match serde_json::to_value(Metrics::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    };
    for (_, m) in rows {
        if let Ok(serde_json::Value::Object(o)) = serde_json::to_value(m) {
            for k in o.keys() {
                if !fields.contains(k) {
                    fields.push(k.clone());
                }
            }
        }
    }
    let mut out = format!("supervisor,{}\n", fields.join(","));
    for (name, m) in rows {
        let v = serde_json::to_value(m).unwrap_or_default();
        let cells: Vec<String> = fields
            .iter()
            .map(|f| match v.get(f) {
                None | Some(serde_json::Value::Null) => String::new(),
                Some(x) => x.to_string(),
            })
            .collect();
        out.push_str(&format!("{name},{}\n", cells.join(",")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::TimeHistogram;

    #[test]
    fn compute_time_quantiles_are_within_one_percent() {
        let mut rng = crate::rng::Rng::new(5);
        let mut h = TimeHistogram::default();
        let mut v: Vec<f64> = (0..20_000)
            .map(|_| 10f64.powf(rng.uniform_in(-6.0, 0.0)))
            .collect();
        v.iter().for_each(|&s| h.add(s));
        v.sort_by(f64::total_cmp);
        for p in [0.0, 0.1, 0.5, 0.9, 0.99, 1.0] {
            let exact = v[((v.len() - 1) as f64 * p).round() as usize];
            let got = h.quantile_s(p);
            assert!((got / exact - 1.0).abs() < 0.008, "p {p}: {got} vs {exact}");
        }
        assert_eq!(h.max_s, v[v.len() - 1]);
        assert!(h.counts.len() <= TimeHistogram::BUCKETS);
        assert_eq!(TimeHistogram::default().quantile_s(0.5), 0.0);
    }
}
