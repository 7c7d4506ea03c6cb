//! The FO supervisor's table (`[supervisor.fo]`): the seed paper's gains and models. The gains
//! and FO's own models are one struct, [`FoGains`], that `[supervisor.fo]` and
//! `[supervisor.fo_switching]` both embed (their keys stay flat in the table); each setting is
//! declared, defaulted, documented and given its range once.

use crate::limits::{Limit, POWER_MAX_KW, TIME_MAX_S, c, o};
use crate::qp::{Backend, QpSettings};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The declared ranges of `[supervisor.fo]`'s own keys (its gains: [`GAINS_RANGES`]).
pub const RANGES: &[Limit] = &[
    c("qb", 0.0, 1e9, "-"),
    c("u0_kw[]", 0.0, POWER_MAX_KW, "kW"),
];

/// The declared ranges of [`FoGains`] (and its `qp` table), wherever the gains are embedded.
pub const GAINS_RANGES: &[Limit] = &[
    o("eta", 0.0, 1e3, "-"),
    o("beta", 0.0, 1e6, "1/s"),
    c("qr", 0.0, 1e6, "1/kW"),
    o("dt_s", 0.0, 86_400.0, "s"),
    c("rate_limits_kw_per_s[]", 0.0, 1e9, "kW/s"),
    o("energy_horizon_s", 0.0, TIME_MAX_S, "s"),
    c("albedo", 0.0, 1.0, "-"),
    c("solar_derate", 0.01, 1.0, "-"),
    c("wind_efficiency", 0.01, 1.0, "-"),
    c("qp.dense_max_iter", 1.0, 10_000.0, "-"),
    c("qp.clarabel_max_iter", 1.0, 10_000.0, "-"),
    c("qp.clarabel_tol", 1e-15, 1e-3, "-"),
    c("qp.clarabel_tol_ktratio", 1e-15, 1e-3, "-"),
    c("qp.clarabel_retry_tol", 1e-15, 1e-3, "-"),
    c("qp.clarabel_retry_tol_ktratio", 1e-15, 1e-3, "-"),
];

/// The declared ranges of FO's saved state.
pub const STATE_RANGES: &[Limit] = &[c("u_kw[]", 0.0, POWER_MAX_KW, "kW")];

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
    #[serde(default = "crate::supervisor::models::default_albedo")]
    pub albedo: f64,
    /// Losses and inverter lumped into one factor of the solar model.
    #[serde(default = "crate::supervisor::models::default_solar_derate")]
    pub solar_derate: f64,
    /// Farm efficiency applied to the wake-free wind model of the available-power bound (1 =
    /// the paper's model); an operator would calibrate it on history (wake losses).
    #[serde(default = "crate::supervisor::models::default_one")]
    pub wind_efficiency: f64,
    /// The QP back ends' settings (`[supervisor.fo.qp]`; every key optional).
    #[serde(default)]
    pub qp: QpSettings,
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
