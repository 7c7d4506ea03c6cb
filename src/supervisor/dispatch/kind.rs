//! What the registry asks of the dispatch kind: its table's ranges, build, cost (the budget's
//! measured LP and MILP solve costs) and search space.

use super::params::{RANGES, WEIGHTS_RANGES};
use super::{Dispatch, DispatchParams};
use crate::config::ScenarioSpec;
use crate::error::Result;
use crate::supervisor::Supervisor;
use crate::supervisor::models::ALBEDO_RANGE;
use crate::supervisor::registry::{
    self, DECISION_WORK_SIMPLE, Dim, Kind, KindCost, KindParams, Scale, Solves, dim,
};

/// `[supervisor.dispatch]`.
pub static KIND: Kind = Kind {
    name: "dispatch",
    reads_forecasts: true,
    parse: registry::parse::<DispatchParams>,
    without_reference: None,
    example: "period_s = 60.0\n",
    ranges: &[
        ("", RANGES),
        ("", WEIGHTS_RANGES),
        ("", crate::limits::MODEL_FACTORS),
        ("", ALBEDO_RANGE),
    ],
    state_ranges: &[],
    model_factors: &[
        ("wind_efficiency", "wind_efficiency"),
        ("solar_derate", "solar_derate"),
    ],
};

/// Work of one dispatch LP period (≈ 38 µs in HiGHS here at 288 periods), in the budget's
/// component-steps; beyond [`LP_LINEAR_PERIODS`] a solve grows as periods^1.5 (measured:
/// 43 200 periods, 8.9 s).
pub const LP_PERIOD_WORK: f64 = 1_000.0;
/// LP size up to which its solve time is about linear in its periods.
pub const LP_LINEAR_PERIODS: f64 = 1_000.0;
/// Work of a `no_simultaneous` dispatch MILP period at [`MILP_REFERENCE_PERIODS`] (260 ms
/// measured for 288); MILPs grow as periods^1.8.
pub const MILP_PERIOD_WORK: f64 = 30_000.0;
/// Size at which [`MILP_PERIOD_WORK`] was measured.
pub const MILP_REFERENCE_PERIODS: f64 = 288.0;
/// Bytes of a planner's LP per period (variables, rows, HiGHS's copies; 3.16 GB measured for
/// 450 000 periods).
pub const LP_BYTES_PER_PERIOD: f64 = 8_000.0;

/// What a tuner may change in dispatch: the objective's weights relative to tracking (whose
/// weight fixes the scale), and the trim's SOC time constant when the plan is trimmed.
const SPACE: &[Dim] = &[
    dim("weights.throughput_per_kwh", 0.01, 100.0, Scale::Log),
    dim("weights.curtail_per_kwh", 0.1, 1_000.0, Scale::Log),
    dim("weights.terminal_per_kwh", 1.0, 10_000.0, Scale::Log),
];
/// [`SPACE`] and the trim's time constant.
const TRIMMED_SPACE: &[Dim] = &[
    dim("weights.throughput_per_kwh", 0.01, 100.0, Scale::Log),
    dim("weights.curtail_per_kwh", 0.1, 1_000.0, Scale::Log),
    dim("weights.terminal_per_kwh", 1.0, 10_000.0, Scale::Log),
    dim("trim_soc_s", 60.0, 86_400.0, Scale::Log),
];

impl KindParams for DispatchParams {
    fn validate(&self, spec: &ScenarioSpec) -> Result<()> {
        DispatchParams::validate(self)?;
        self.validate_against(spec.time.dt_s)
    }
    fn build(&self, name: &str) -> Box<dyn Supervisor> {
        Box::new(Dispatch::new(name, self.clone()))
    }
    fn cost(&self, spec: &ScenarioSpec) -> KindCost {
        let duration = spec.time.duration_s;
        let periods = (self.horizon_s.unwrap_or(duration) / self.period_s).ceil();
        let count = self.replan_every_s.map_or(1.0, |e| (duration / e).ceil());
        // HiGHS: an LP grows as periods^1.5 beyond a thousand periods, the MILP as periods^1.8.
        let work = if self.no_simultaneous {
            periods * MILP_PERIOD_WORK * (periods / MILP_REFERENCE_PERIODS).max(1.0).powf(0.8)
        } else {
            periods * LP_PERIOD_WORK * (periods / LP_LINEAR_PERIODS).max(1.0).sqrt()
        };
        KindCost {
            decision_work: DECISION_WORK_SIMPLE,
            solves: vec![Solves {
                count,
                work,
                memory_bytes: periods * LP_BYTES_PER_PERIOD,
                what: format!("LP of {periods} periods"),
                keys: vec!["horizon_s", "period_s", "replan_every_s"],
            }],
            lookahead_s: self.horizon_s,
            lookahead_key: "horizon_s",
            forecast_issues: count,
        }
    }
    fn search_space(&self) -> &'static [Dim] {
        if self.trim_soc_s.is_some() {
            TRIMMED_SPACE
        } else {
            SPACE
        }
    }
}
