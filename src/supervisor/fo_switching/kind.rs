//! What the registry asks of the `fo_switching` kind: its table's ranges (its own, the FO
//! gains', and the selectors'), build, cost (the mode MILP's re-plans) and search space.

use super::mode::HYSTERESIS_RANGES;
use super::mode_params::MILP_RANGES;
use super::params::RANGES;
use super::{FoSwitching, FoSwitchingParams, SelectorKind};
use crate::config::ScenarioSpec;
use crate::error::Result;
use crate::supervisor::Supervisor;
use crate::supervisor::dispatch::{LP_BYTES_PER_PERIOD, WEIGHTS_RANGES};
use crate::supervisor::fo::{GAINS_RANGES, decision_work, stable};
use crate::supervisor::models::ALBEDO_RANGE;
use crate::supervisor::registry::{self, Dim, Kind, KindCost, KindParams, Scale, Solves, dim};

/// `[supervisor.fo_switching]`.
pub static KIND: Kind = Kind {
    name: "fo_switching",
    reads_forecasts: true,
    parse: registry::parse::<FoSwitchingParams>,
    without_reference: None,
    example: "qr = 0.3\nqb_charging = 10.0\nqb_discharging = 10.0\n",
    ranges: &[
        ("", RANGES),
        ("", GAINS_RANGES),
        ("milp.", MILP_RANGES),
        ("milp.", WEIGHTS_RANGES),
        ("milp.", crate::limits::MODEL_FACTORS),
        ("milp.", ALBEDO_RANGE),
        ("hysteresis.", HYSTERESIS_RANGES),
    ],
    state_ranges: &[],
    model_factors: &[
        ("wind_efficiency", "wind_efficiency"),
        ("solar_derate", "solar_derate"),
        ("milp.wind_efficiency", "wind_efficiency"),
        ("milp.solar_derate", "solar_derate"),
        ("hysteresis.wind_efficiency", "wind_efficiency"),
    ],
};

/// Work of one mode-MILP period (conservative: the first version took 0.3–1 ms a period at 60
/// binary intervals; the default 20-period horizon takes ~0.2 ms a period), in the budget's
/// component-steps.
pub const MILP_INTERVAL_WORK: f64 = 30_000.0;

/// What a tuner may change: FO's gains and mode weights, the switch threshold, and each
/// selector's main setting.
const SPACE: &[Dim] = &[
    dim("eta", 0.05, 1.0, Scale::Log),
    dim("beta", 0.01, 10.0, Scale::Log),
    dim("qr", 1e-4, 10.0, Scale::Log),
    dim("qb_charging", 1e-3, 1e3, Scale::Log),
    dim("qb_discharging", 1e-3, 1e3, Scale::Log),
    dim("switch_threshold_kw", 1.0, 5_000.0, Scale::Log),
    dim("milp.switch_penalty", 1.0, 10_000.0, Scale::Log),
    dim("hysteresis.band_kw", 100.0, 20_000.0, Scale::Log),
];

impl KindParams for FoSwitchingParams {
    fn validate(&self, spec: &ScenarioSpec) -> Result<()> {
        FoSwitchingParams::validate(self)?;
        self.milp.validate_against(spec.time.dt_s)
    }
    fn build(&self, name: &str) -> Box<dyn Supervisor> {
        Box::new(FoSwitching::new(name, self.clone()))
    }
    fn cost(&self, spec: &ScenarioSpec) -> KindCost {
        let decision_work = decision_work(&self.gains);
        if self.selector != SelectorKind::Milp {
            return KindCost {
                decision_work,
                ..KindCost::default()
            };
        }
        let p = &self.milp;
        // Intervals of one horizon (never more than the run has), of which the near ones carry
        // binary modes and the rest are pooled into far periods.
        let intervals = (p.horizon_s.min(spec.time.duration_s) / p.interval_s)
            .ceil()
            .max(1.0);
        let binary = intervals.min(p.near_intervals() as f64);
        let periods = binary + ((intervals - binary) / p.far_intervals() as f64).ceil();
        let count = (spec.time.duration_s / p.replan_every_s).ceil();
        KindCost {
            decision_work,
            solves: vec![Solves {
                count,
                // Branch and bound grows as binaries^1.8 beyond an hour of minutes.
                work: periods * MILP_INTERVAL_WORK * (binary / 60.0).max(1.0).powf(0.8),
                // The forecast is sampled per interval before the far ones are pooled.
                memory_bytes: intervals * LP_BYTES_PER_PERIOD,
                what: format!("mode MILP of {periods} periods, {binary} with binary modes"),
                keys: vec![
                    "milp.horizon_s",
                    "milp.interval_s",
                    "milp.replan_every_s",
                    "milp.near_s",
                    "milp.far_interval_s",
                ],
            }],
            lookahead_s: Some(p.horizon_s),
            lookahead_key: "milp.horizon_s",
            forecast_issues: count,
        }
    }
    fn search_space(&self) -> &'static [Dim] {
        SPACE
    }
    fn admits(&self, candidate: &[f64], period_s: f64) -> std::result::Result<(), String> {
        let [eta, beta, qr, ..] = candidate else {
            return Err(format!(
                "{} values for {} dimensions",
                candidate.len(),
                SPACE.len()
            ));
        };
        if candidate.len() != SPACE.len() {
            return Err(format!(
                "{} values for {} dimensions",
                candidate.len(),
                SPACE.len()
            ));
        }
        // Discharging frees three load inputs, the most of any mode it may run in.
        stable(self.dt_s.unwrap_or(period_s), *eta, *qr, *beta, 3)
    }
}
