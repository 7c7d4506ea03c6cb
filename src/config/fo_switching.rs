//! The `fo_switching` supervisor's table: FO following a mode selector.

use super::{Backend, HysteresisParams, MilpParams};
use serde::{Deserialize, Serialize};

/// Which selector drives the modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SelectorKind {
    /// The receding-horizon MILP (hysteresis as its fallback).
    #[default]
    Milp,
    /// The hysteresis rule.
    Hysteresis,
}

fn default_threshold() -> f64 {
    1.0
}

/// Parameters of `[supervisor.fo_switching]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FoSwitchingParams {
    /// The selector.
    #[serde(default)]
    pub selector: SelectorKind,
    /// FO gain `eta`.
    #[serde(default = "super::fo::default_eta")]
    pub eta: f64,
    /// FO CBF gain `beta`, 1/s.
    #[serde(default = "super::fo::default_beta")]
    pub beta: f64,
    /// Tracking weight `Qr`, 1/kW.
    pub qr: f64,
    /// Battery weight `Qb` while charging.
    pub qb_charging: f64,
    /// Battery weight `Qb` while discharging.
    pub qb_discharging: f64,
    /// Euler step, s; default the supervisory period.
    pub dt_s: Option<f64>,
    /// Rate limits `|theta_i| <= r_i`, kW/s.
    pub rate_limits_kw_per_s: Option<[f64; 5]>,
    /// QP back end.
    #[serde(default)]
    pub backend: Backend,
    /// `dT` of the battery energy bounds, s.
    pub energy_horizon_s: Option<f64>,
    /// Albedo of FO's solar model.
    #[serde(default = "crate::config::models::default_albedo")]
    pub albedo: f64,
    /// Derate of FO's solar model.
    #[serde(default = "crate::config::models::default_solar_derate")]
    pub solar_derate: f64,
    /// Farm efficiency of FO's wake-free wind model (1 = the paper's).
    #[serde(default = "crate::config::models::default_one")]
    pub wind_efficiency: f64,
    /// How often the selector is asked, s; default the MILP interval (60 s).
    pub select_every_s: Option<f64>,
    /// A switch completes when the outgoing battery path is below this, kW.
    #[serde(default = "default_threshold")]
    pub switch_threshold_kw: f64,
    /// MILP selector parameters.
    #[serde(default)]
    pub milp: MilpParams,
    /// Hysteresis parameters (the selector, or the MILP's fallback).
    #[serde(default)]
    pub hysteresis: HysteresisParams,
}
