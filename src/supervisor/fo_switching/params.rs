//! The `fo_switching` supervisor's table: FO following a mode selector, with the declared
//! ranges of its own keys.

use super::mode::{HysteresisParams, MilpParams};
use crate::limits::{Limit, POWER_MAX_KW, c, o};
use crate::supervisor::fo::{FoGains, split_gains};
use serde::{Deserialize, Serialize};

/// The declared ranges of `[supervisor.fo_switching]`'s own keys (its FO gains, selectors'
/// tables and the MILP's planner groups are declared with their structs).
pub const RANGES: &[Limit] = &[
    c("qb_charging", 0.0, 1e9, "-"),
    c("qb_discharging", 0.0, 1e9, "-"),
    o("select_every_s", 0.0, 86_400.0, "s"),
    c("switch_threshold_kw", 0.0, POWER_MAX_KW, "kW"),
];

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

/// Parameters of `[supervisor.fo_switching]`: the selector's, the battery weights of the two
/// modes, and the shared [`FoGains`] (read through `Deref`: `p.eta`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoSwitchingParams {
    /// The selector.
    pub selector: SelectorKind,
    /// Battery weight `Qb` while charging.
    pub qb_charging: f64,
    /// Battery weight `Qb` while discharging.
    pub qb_discharging: f64,
    /// How often the selector is asked, s; default the MILP interval (60 s).
    pub select_every_s: Option<f64>,
    /// A switch completes when the outgoing battery path is below this, kW.
    pub switch_threshold_kw: f64,
    /// MILP selector parameters.
    pub milp: MilpParams,
    /// Hysteresis parameters (the selector, or the MILP's fallback).
    pub hysteresis: HysteresisParams,
    /// FO's gains and models.
    #[serde(flatten)]
    pub gains: FoGains,
}

/// `[supervisor.fo_switching]`'s own keys.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Own {
    #[serde(default)]
    selector: SelectorKind,
    qb_charging: f64,
    qb_discharging: f64,
    select_every_s: Option<f64>,
    #[serde(default = "default_threshold")]
    switch_threshold_kw: f64,
    #[serde(default)]
    milp: MilpParams,
    #[serde(default)]
    hysteresis: HysteresisParams,
}

impl std::ops::Deref for FoSwitchingParams {
    type Target = FoGains;
    fn deref(&self) -> &FoGains {
        &self.gains
    }
}

impl<'de> Deserialize<'de> for FoSwitchingParams {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let own = [
            "selector",
            "qb_charging",
            "qb_discharging",
            "select_every_s",
            "switch_threshold_kw",
            "milp",
            "hysteresis",
        ];
        let (o, gains): (Own, FoGains) = split_gains(d, &own)?;
        Ok(FoSwitchingParams {
            selector: o.selector,
            qb_charging: o.qb_charging,
            qb_discharging: o.qb_discharging,
            select_every_s: o.select_every_s,
            switch_threshold_kw: o.switch_threshold_kw,
            milp: o.milp,
            hysteresis: o.hysteresis,
            gains,
        })
    }
}
