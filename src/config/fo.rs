//! The FO supervisor's table (`[supervisor.fo]`): the seed paper's gains and models. The gains
//! and FO's own models are one struct, [`FoGains`], that `[supervisor.fo]` and
//! `[supervisor.fo_switching]` both embed (their keys stay flat in the table); each setting is
//! declared, defaulted and documented once.

use super::Backend;
use serde::de::DeserializeOwned;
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

/// FO's gains and its own plant models, shared by `[supervisor.fo]` and
/// `[supervisor.fo_switching]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FoGains {
    /// Control gain `eta` (paper 0.95).
    #[serde(default = "default_eta")]
    pub eta: f64,
    /// Constraint (CBF) gain `beta`, 1/s (paper 1.0).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Tracking weight `Qr`, 1/kW (paper: 45 charging, 10 discharging).
    pub qr: f64,
    /// Euler step, s; default the supervisory period.
    pub dt_s: Option<f64>,
    /// Rate limits `|theta_i| <= r_i`, kW/s, in the paper's input order; 0 means none.
    pub rate_limits_kw_per_s: Option<[f64; 5]>,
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
    /// The QP back ends' settings (`[supervisor.fo.qp]`; every key optional).
    #[serde(default)]
    pub qp: QpSettings,
}

/// Settings of FO's QP back ends (`[supervisor.fo.qp]`, `[supervisor.fo_switching.qp]`), each
/// defaulted in [`QpSettings::default`] and documented here, after Clarabel's own
/// `DefaultSettings`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct QpSettings {
    /// Iteration cap of the dense active-set back end, constraint additions plus drops
    /// (default 200; a 5-variable problem needs a handful).
    pub dense_max_iter: u32,
    /// Interior-point iteration cap of Clarabel (default 100).
    pub clarabel_max_iter: u32,
    /// Clarabel's absolute and relative gap and its feasibility tolerance, on the problem
    /// scaled to unit magnitude (default 1e-12, much tighter than Clarabel's 1e-8: an
    /// interior-point gap `g` leaves the set points off by about `sqrt(g)`, and the two back
    /// ends must agree to 1e-6).
    pub clarabel_tol: f64,
    /// Clarabel's KKT-ratio tolerance (default 1e-10).
    pub clarabel_tol_ktratio: f64,
    /// The gap and feasibility tolerance of the one retry after a numerical failure (default
    /// 1e-10).
    pub clarabel_retry_tol: f64,
    /// The KKT-ratio tolerance of that retry (default 1e-8).
    pub clarabel_retry_tol_ktratio: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            dense_max_iter: 200,
            clarabel_max_iter: 100,
            clarabel_tol: 1e-12,
            clarabel_tol_ktratio: 1e-10,
            clarabel_retry_tol: 1e-10,
            clarabel_retry_tol_ktratio: 1e-8,
        }
    }
}

/// The keys of [`FoGains`].
pub const FO_GAIN_KEYS: &[&str] = &[
    "eta",
    "beta",
    "qr",
    "dt_s",
    "rate_limits_kw_per_s",
    "backend",
    "energy_horizon_s",
    "albedo",
    "solar_derate",
    "wind_efficiency",
    "qp",
];

/// Parameters of the FO supervisor (scenario table `[supervisor.fo]`): its mode, battery
/// weight and start, and the shared [`FoGains`] (read through `Deref`: `p.eta`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoParams {
    /// Battery mode.
    pub mode: FoMode,
    /// Battery weight `Qb` (paper: 2 charging, 80 discharging).
    pub qb: f64,
    /// Initial set points, kW; default: measured wind and solar to the load, battery idle.
    pub u0_kw: Option<[f64; 5]>,
    /// The gains and models.
    #[serde(flatten)]
    pub gains: FoGains,
}

/// `[supervisor.fo]`'s own keys, read with `deny_unknown_fields` after the gains are split off.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FoOwn {
    mode: FoMode,
    qb: f64,
    u0_kw: Option<[f64; 5]>,
}

impl std::ops::Deref for FoParams {
    type Target = FoGains;
    fn deref(&self) -> &FoGains {
        &self.gains
    }
}

/// Reads a table whose keys are split between a kind's own struct `O` (`own` lists its keys)
/// and [`FoGains`], each with `deny_unknown_fields`; a key of neither is an unknown field that
/// names both sets, so a misspelt key stays an error (serde's `flatten` cannot do that).
pub fn split_gains<'de, D, O>(d: D, own: &[&str]) -> Result<(O, FoGains), D::Error>
where
    D: serde::Deserializer<'de>,
    O: DeserializeOwned,
{
    use serde::de::Error as _;
    let table = toml::Table::deserialize(d)?;
    if let Some(k) = table
        .keys()
        .find(|k| !own.contains(&k.as_str()) && !FO_GAIN_KEYS.contains(&k.as_str()))
    {
        let all: Vec<String> = own
            .iter()
            .chain(FO_GAIN_KEYS)
            .map(|k| format!("`{k}`"))
            .collect();
        return Err(D::Error::custom(format!(
            "unknown field `{k}`, expected one of {}",
            all.join(", ")
        )));
    }
    let (mut mine, mut gains) = (toml::Table::new(), toml::Table::new());
    for (k, v) in table {
        if own.contains(&k.as_str()) {
            mine.insert(k, v);
        } else {
            gains.insert(k, v);
        }
    }
    let o = toml::Value::Table(mine)
        .try_into()
        .map_err(|e: toml::de::Error| D::Error::custom(e.to_string()))?;
    let g = toml::Value::Table(gains)
        .try_into()
        .map_err(|e: toml::de::Error| D::Error::custom(e.to_string()))?;
    Ok((o, g))
}

impl<'de> Deserialize<'de> for FoParams {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (o, gains): (FoOwn, FoGains) = split_gains(d, &["mode", "qb", "u0_kw"])?;
        Ok(FoParams {
            mode: o.mode,
            qb: o.qb,
            u0_kw: o.u0_kw,
            gains,
        })
    }
}

/// FO's default `eta` (the paper's).
pub(crate) fn default_eta() -> f64 {
    0.95
}

/// FO's default `beta`, 1/s (the paper's).
pub(crate) fn default_beta() -> f64 {
    1.0
}
