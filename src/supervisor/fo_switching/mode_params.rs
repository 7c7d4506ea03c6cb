//! The mode selectors' tables (`[supervisor.fo_switching.milp]`, `.hysteresis`), with their
//! declared ranges.

use crate::limits::{Limit, POWER_MAX_KW, TIME_MAX_S, c, o};
use crate::supervisor::dispatch::Weights;
use serde::{Deserialize, Serialize};

/// The declared ranges of [`HysteresisParams`].
pub const HYSTERESIS_RANGES: &[Limit] = &[
    c("band_kw", 0.0, POWER_MAX_KW, "kW"),
    c("soc_margin", 0.0, 0.5, "-"),
    c("min_dwell_s", 0.0, TIME_MAX_S, "s"),
    c("filter_s", 0.0, TIME_MAX_S, "s"),
    c("wind_efficiency", 0.01, 1.0, "-"),
];

/// The declared ranges of [`MilpParams`]: its own keys, then the planners' shared groups (the
/// weights, the model factors and the albedo).
pub const MILP_GROUPS: &[(&str, &[Limit])] = &[
    ("", MILP_RANGES),
    ("", crate::supervisor::dispatch::WEIGHTS_RANGES),
    ("", crate::limits::MODEL_FACTORS),
    ("", crate::supervisor::models::ALBEDO_RANGE),
];

/// The declared ranges of [`MilpParams`]' own keys.
pub(super) const MILP_RANGES: &[Limit] = &[
    o("interval_s", 0.0, 86_400.0, "s"),
    o("horizon_s", 0.0, 30.0 * 86_400.0, "s"),
    o("replan_every_s", 0.0, 30.0 * 86_400.0, "s"),
    o("near_s", 0.0, 30.0 * 86_400.0, "s"),
    o("far_interval_s", 0.0, 86_400.0, "s"),
    c("dwell_intervals", 1.0, 10_000.0, "-"),
    c("switch_penalty", 0.0, 1e9, "-"),
    c("mode_cost", 0.0, 1e9, "-"),
    c("stored_value_per_kwh", 0.0, 1e6, "1/kWh"),
    c("samples_per_interval", 1.0, 1000.0, "-"),
    c("mip_gap", 0.0, 1.0, "-"),
    o("time_limit_s", 0.0, 3600.0, "s"),
];

fn default_band() -> f64 {
    2000.0
}

fn default_margin() -> f64 {
    0.005
}

fn default_dwell_s() -> f64 {
    300.0
}

fn default_filter() -> f64 {
    60.0
}

/// Parameters of the hysteresis selector (`[supervisor.fo_switching.hysteresis]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HysteresisParams {
    /// Dead band on the filtered surplus (available generation − demand), kW: charge above
    /// `+band`, discharge below `−band`, keep the mode in between.
    #[serde(default = "default_band")]
    pub band_kw: f64,
    /// Stop charging (idle) within this SOC of the upper limit, discharging within it of the lower.
    #[serde(default = "default_margin")]
    pub soc_margin: f64,
    /// A mode lasts at least this long, s.
    #[serde(default = "default_dwell_s")]
    pub min_dwell_s: f64,
    /// Time constant of the surplus filter, s.
    #[serde(default = "default_filter")]
    pub filter_s: f64,
    /// Farm efficiency applied to the wake-free wind model.
    #[serde(default = "crate::supervisor::models::default_one")]
    pub wind_efficiency: f64,
}

impl Default for HysteresisParams {
    fn default() -> Self {
        HysteresisParams {
            band_kw: default_band(),
            soc_margin: default_margin(),
            min_dwell_s: default_dwell_s(),
            filter_s: default_filter(),
            wind_efficiency: 1.0,
        }
    }
}

fn default_interval() -> f64 {
    60.0
}

fn default_horizon() -> f64 {
    3600.0
}

fn default_replan() -> f64 {
    300.0
}

fn default_dwell() -> usize {
    5
}

fn default_switch_penalty() -> f64 {
    500.0
}

fn default_mode_cost() -> f64 {
    0.01
}

fn default_stored() -> f64 {
    10.0
}

fn default_samples() -> usize {
    3
}

/// A safety net only: the deterministic limit is the node cap
/// (`crate::supervisor::dispatch::lp::MIP_MAX_NODES`); a wall-clock limit that binds makes the
/// selection depend on the machine's load.
fn default_time_limit() -> f64 {
    60.0
}

fn default_gap() -> f64 {
    1e-3
}

/// Parameters of the MILP selector (`[supervisor.fo_switching.milp]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MilpParams {
    /// Interval of one mode binary, s (default 60).
    #[serde(default = "default_interval")]
    pub interval_s: f64,
    /// Receding horizon, s (default 3600: 10 one-minute intervals and ten 5-min periods).
    #[serde(default = "default_horizon")]
    pub horizon_s: f64,
    /// Re-plan period, s, a multiple of `interval_s` (default 300); between re-plans the plan's
    /// mode of the current interval is used.
    #[serde(default = "default_replan")]
    pub replan_every_s: f64,
    /// The near part of the horizon, planned at `interval_s` with binary modes, s (default:
    /// `replan_every_s` plus the dwell, `dwell_intervals * interval_s` — the modes a re-plan uses
    /// and the dwell they commit to; a multiple of `interval_s`, at least `replan_every_s`).
    #[serde(default)]
    pub near_s: Option<f64>,
    /// Interval beyond `near_s`, s, a multiple of `interval_s` (default: the shortest multiple of
    /// `interval_s` of at least 300 s): the far part only carries the value of stored energy, so
    /// its modes are relaxed to [0, 1] and its forecast averaged over these longer periods
    /// (`near_s = horizon_s` restores the uniform, all-binary horizon).
    #[serde(default)]
    pub far_interval_s: Option<f64>,
    /// Minimum intervals a mode lasts once entered.
    #[serde(default = "default_dwell")]
    pub dwell_intervals: usize,
    /// Cost of switching a mode binary (objective units: the weights are per kWh).
    #[serde(default = "default_switch_penalty")]
    pub switch_penalty: f64,
    /// Cost per interval of a non-idle mode (ties go to idle).
    #[serde(default = "default_mode_cost")]
    pub mode_cost: f64,
    /// Value of energy left in the battery at the horizon's end, per kWh below the upper limit.
    #[serde(default = "default_stored")]
    pub stored_value_per_kwh: f64,
    /// Tracking, throughput and curtailment weights (the terminal weight is `stored_value_per_kwh`).
    #[serde(default)]
    pub weights: Weights,
    /// Forecast samples averaged per interval.
    #[serde(default = "default_samples")]
    pub samples_per_interval: usize,
    /// Relative MIP gap at which the solve stops (default 1e-3).
    #[serde(default = "default_gap")]
    pub mip_gap: f64,
    /// Solver time limit, s: a safety net (the node cap is the deterministic limit).
    #[serde(default = "default_time_limit")]
    pub time_limit_s: f64,
    /// Farm efficiency applied to the wake-free wind model.
    #[serde(default = "crate::supervisor::models::default_one")]
    pub wind_efficiency: f64,
    /// Derate of the solar model.
    #[serde(default = "crate::supervisor::models::default_solar_derate")]
    pub solar_derate: f64,
    /// Albedo of the solar model.
    #[serde(default = "crate::supervisor::models::default_albedo")]
    pub albedo: f64,
}

impl Default for MilpParams {
    fn default() -> Self {
        MilpParams {
            interval_s: default_interval(),
            horizon_s: default_horizon(),
            replan_every_s: default_replan(),
            near_s: None,
            far_interval_s: None,
            dwell_intervals: default_dwell(),
            switch_penalty: default_switch_penalty(),
            mode_cost: default_mode_cost(),
            stored_value_per_kwh: default_stored(),
            weights: Weights::default(),
            samples_per_interval: default_samples(),
            time_limit_s: default_time_limit(),
            mip_gap: default_gap(),
            wind_efficiency: 1.0,
            solar_derate: crate::supervisor::models::default_solar_derate(),
            albedo: crate::supervisor::models::default_albedo(),
        }
    }
}
