//! The FO supervisor's table (`[supervisor.fo]`): the seed paper's gains and models.

use super::Backend;
use serde::{Deserialize, Serialize};

/// The battery mode FO runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoMode {
    /// Cost `Qr/2 e^2 - Qb (P_wb + P_sb)`, equality `P_bdl = 0`.
    Charging,
    /// Cost `Qr/2 e^2 + Qb P_bl`, equality `P_wdb + P_sdb = 0`.
    Discharging,
    /// Cost `Qr/2 e^2`, both equalities `P_bdl = 0` and `P_wdb + P_sdb = 0` (the battery path
    /// decays through the CBF; used between modes by `fo_switching`).
    Idle,
}

/// Parameters of the FO supervisor (scenario table `[supervisor.fo]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FoParams {
    /// Battery mode.
    pub mode: FoMode,
    /// Control gain `eta` (paper 0.95).
    #[serde(default = "default_eta")]
    pub eta: f64,
    /// Constraint (CBF) gain `beta`, 1/s (paper 1.0).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Tracking weight `Qr`, 1/kW (paper: 45 charging, 10 discharging).
    pub qr: f64,
    /// Battery weight `Qb` (paper: 2 charging, 80 discharging).
    pub qb: f64,
    /// Euler step, s; default the supervisory period.
    pub dt_s: Option<f64>,
    /// Rate limits `|theta_i| <= r_i`, kW/s, in the paper's input order; 0 means none.
    pub rate_limits_kw_per_s: Option<[f64; 5]>,
    /// Initial set points, kW; default: measured wind and solar to the load, battery idle.
    pub u0_kw: Option<[f64; 5]>,
    /// QP back end.
    #[serde(default)]
    pub backend: Backend,
    /// `dT` of the battery energy bounds, s; default the Euler step (as the paper).
    pub energy_horizon_s: Option<f64>,
    /// Ground albedo of the irradiance model.
    #[serde(default = "crate::config::models::default_albedo")]
    pub albedo: f64,
    /// Losses and inverter lumped into one factor of the solar model.
    #[serde(default = "crate::config::models::default_solar_derate")]
    pub solar_derate: f64,
    /// Farm efficiency applied to the wake-free wind model of the available-power bound (1 =
    /// the paper's model); an operator would calibrate it on history (wake losses).
    #[serde(default = "crate::config::models::default_one")]
    pub wind_efficiency: f64,
}

/// FO's default `eta` (the paper's).
pub(crate) fn default_eta() -> f64 {
    0.95
}

/// FO's default `beta`, 1/s (the paper's).
pub(crate) fn default_beta() -> f64 {
    1.0
}
