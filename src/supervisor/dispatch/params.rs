//! The dispatch supervisor's table (`[supervisor.dispatch]`) and the planners' weights, with
//! their declared ranges.

use crate::limits::{Limit, TIME_MAX_S, c, o};
use serde::{Deserialize, Serialize};

/// The declared ranges of `[supervisor.dispatch]`'s own keys.
pub const RANGES: &[Limit] = &[
    o("period_s", 0.0, 86_400.0, "s"),
    o("replan_every_s", 0.0, TIME_MAX_S, "s"),
    o("horizon_s", 0.0, TIME_MAX_S, "s"),
    o("trim_soc_s", 0.0, 1e7, "s"),
    c("terminal_soc", 0.0, 1.0, "-"),
    c("samples_per_period", 1.0, 1000.0, "-"),
    o("time_limit_s", 0.0, 3600.0, "s"),
];

/// The declared ranges of [`Weights`] (a planner's `weights` table: dispatch and the mode MILP).
pub const WEIGHTS_RANGES: &[Limit] = &[
    c("weights.track_per_kwh", 0.0, 1e9, "1/kWh"),
    c("weights.throughput_per_kwh", 0.0, 1e9, "1/kWh"),
    c("weights.curtail_per_kwh", 0.0, 1e9, "1/kWh"),
    c("weights.terminal_per_kwh", 0.0, 1e9, "1/kWh"),
];

/// Parameters of the dispatch supervisor (`[supervisor.dispatch]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DispatchParams {
    /// Dispatch resolution, s (default 300).
    #[serde(default = "default_period")]
    pub period_s: f64,
    /// Re-plan period, s (a multiple of `period_s`); absent = solve once at the start (day-ahead).
    pub replan_every_s: Option<f64>,
    /// Horizon of each plan, s; default to the end of the run.
    pub horizon_s: Option<f64>,
    /// A binary per period so the battery cannot charge and discharge in the same period (MILP).
    #[serde(default)]
    pub no_simultaneous: bool,
    /// Interpolate the schedule between period centres instead of holding it.
    #[serde(default)]
    pub interpolate: bool,
    /// Send a generator its rating, not the forecast, when the plan does not curtail it, so the
    /// plant delivers what the weather actually gives (an operator curtails only on purpose).
    #[serde(default)]
    pub uncap_uncurtailed: bool,
    /// Objective weights.
    #[serde(default)]
    pub weights: Weights,
    /// Terminal SOC target; default the SOC measured at the first plan.
    pub terminal_soc: Option<f64>,
    /// Forecast samples averaged per period.
    #[serde(default = "default_samples")]
    pub samples_per_period: usize,
    /// Solver time limit per plan, s.
    #[serde(default = "default_time_limit")]
    pub time_limit_s: f64,
    /// Farm efficiency the planner applies to its wake-free wind model (1 = the paper's model);
    /// an operator would calibrate it on history (wake and availability losses).
    #[serde(default = "crate::supervisor::models::default_one")]
    pub wind_efficiency: f64,
    /// Derate of the planner's solar model (losses and inverter).
    #[serde(default = "crate::supervisor::models::default_solar_derate")]
    pub solar_derate: f64,
    /// Albedo of the planner's solar model.
    #[serde(default = "crate::supervisor::models::default_albedo")]
    pub albedo: f64,
    /// Real-time trim: follow the plan with a feedback correction every supervisory step —
    /// the battery (within its power and SOC limits) and curtailable generation absorb the
    /// deviation from the measured demand, and the SOC is steered back toward the plan's with
    /// this time constant, s. Absent: the plan is played open loop.
    pub trim_soc_s: Option<f64>,
}

fn default_period() -> f64 {
    300.0
}

fn default_samples() -> usize {
    5
}

fn default_time_limit() -> f64 {
    10.0
}

/// Objective weights (per kWh).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// Tracking error (shortfall and surplus).
    #[serde(default = "w_track")]
    pub track_per_kwh: f64,
    /// Battery throughput (charge + discharge).
    #[serde(default = "w_thru")]
    pub throughput_per_kwh: f64,
    /// Curtailment.
    #[serde(default = "w_curt")]
    pub curtail_per_kwh: f64,
    /// Missing terminal energy.
    #[serde(default = "w_term")]
    pub terminal_per_kwh: f64,
}

fn w_track() -> f64 {
    1000.0
}

fn w_thru() -> f64 {
    1.0
}

fn w_curt() -> f64 {
    5.0
}

fn w_term() -> f64 {
    50.0
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            track_per_kwh: w_track(),
            throughput_per_kwh: w_thru(),
            curtail_per_kwh: w_curt(),
            terminal_per_kwh: w_term(),
        }
    }
}
