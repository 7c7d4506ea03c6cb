//! Which forecast a supervisor gets (`[supervisor.forecast.*]`).

use serde::{Deserialize, Serialize};

/// How a forecast treats the demand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DemandForecast {
    /// The demand is known ahead (a schedule the plant has committed to).
    #[default]
    Perfect,
    /// The demand at the issue time is held.
    Persistence,
}

/// Parameters of the noisy forecast's error process.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseParams {
    /// Standard deviation of the log-error at one hour of lead (e.g. 0.15 for 15 %).
    pub spread_1h: f64,
    /// Correlation time of the error along the lead time, s.
    #[serde(default = "default_corr")]
    pub correlation_time_s: f64,
    /// Mean log-error (a systematic over- or under-forecast).
    #[serde(default)]
    pub bias: f64,
    /// Resolution of the error path, s.
    #[serde(default = "default_res")]
    pub resolution_s: f64,
    /// Added to the scenario seed for this forecast's draws.
    #[serde(default)]
    pub seed_offset: u64,
    /// How the demand is forecast.
    #[serde(default)]
    pub demand: DemandForecast,
}

fn default_corr() -> f64 {
    3.0 * 3600.0
}

fn default_res() -> f64 {
    60.0
}

/// Which forecast a supervisor gets (`[supervisor.forecast.*]`; default perfect).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ForecastSpec {
    /// True weather and demand.
    Perfect {},
    /// Weather at the issue time held.
    Persistence {
        /// How the demand is forecast.
        #[serde(default)]
        demand: DemandForecast,
    },
    /// True resource times a seeded lead-dependent error.
    Noisy(NoiseParams),
    /// Values from a CSV.
    File {
        /// The CSV (relative to the scenario).
        path: std::path::PathBuf,
    },
    /// The plant's own available power with perfect weather (an upper bound, not a baseline).
    Oracle {},
}
