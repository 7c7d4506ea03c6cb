//! The rule-based supervisor's table (`[supervisor.rule_based]`): hycon's rules, the 0.6
//! `Baseline` or the 0.8 `Generic`, with the declared ranges of its keys and of its state.

use crate::limits::{Limit, POWER_MAX_KW, c, o};
use serde::{Deserialize, Serialize};

/// The declared ranges of `[supervisor.rule_based]`.
pub const RANGES: &[Limit] = &[
    c("soc_threshold", 0.0, 1.0, "-"),
    o("filter_alpha", 0.0, 1.0, "-"),
    c("saturation_fraction", 0.0, 1.0, "-"),
    c("proportional_gain", 0.0, 100.0, "-"),
];

/// The declared ranges of the rule's saved state ([`super::RuleState`]).
pub const STATE_RANGES: &[Limit] = &[
    c("filtered_wind_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("filtered_solar_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("wind_reference_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("solar_reference_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
];

/// The baseline rules' keys, which the Generic rules do not have.
pub const BASELINE_ONLY_KEYS: &[&str] = &[
    "soc_threshold",
    "filter_alpha",
    "saturation_fraction",
    "filter_init",
];

/// How the measurement filter starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterInit {
    /// From zero, as hycon does.
    #[default]
    Zero,
    /// From the first measurement.
    FirstMeasurement,
}

/// Which of hycon's hybrid supervisory rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RuleVariant {
    /// hycon 0.6's `HybridSupervisoryControllerBaseline` (filtered measurements, five branches).
    #[default]
    Baseline,
    /// hycon 0.8's `HybridSupervisoryControllerGeneric` driving `WindFarmPowerTrackingController`,
    /// `SolarPassthroughController` and `BatteryPassthroughController`.
    Generic,
}

/// A plant component, for the Generic rule's curtailment order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RuleComponent {
    /// The wind farm.
    Wind,
    /// The solar farm.
    Solar,
    /// The battery.
    Battery,
}

/// Parameters of the rule-based supervisor.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RuleParams {
    /// SOC above which the battery is treated as full (hycon: 0.89).
    #[serde(default = "default_threshold")]
    pub soc_threshold: f64,
    /// Weight of the new measurement in the first-order filter, per period (hycon: 0.1).
    #[serde(default = "default_alpha")]
    pub filter_alpha: f64,
    /// Relative gap between reference and power that marks a generator saturated (hycon: 0.05).
    #[serde(default = "default_sat")]
    pub saturation_fraction: f64,
    /// Filter start.
    #[serde(default)]
    pub filter_init: FilterInit,
    /// Which rules: `baseline` (hycon 0.6, the default) or `generic` (hycon 0.8).
    #[serde(default)]
    pub variant: RuleVariant,
    /// Generic: the wind farm power-tracking controller's proportional gain (default 1, as
    /// hycon's).
    pub proportional_gain: Option<f64>,
    /// Generic: the order in which components are curtailed when the reference binds, first
    /// curtailed first; components are brought in along its reverse (default, as hycon's:
    /// the reverse of wind, solar, battery). It lists exactly the components the plant has.
    pub curtailment_order: Option<Vec<RuleComponent>>,
}

fn default_threshold() -> f64 {
    0.89
}

fn default_alpha() -> f64 {
    0.1
}

fn default_sat() -> f64 {
    0.05
}

impl Default for RuleParams {
    fn default() -> Self {
        RuleParams {
            soc_threshold: default_threshold(),
            filter_alpha: default_alpha(),
            saturation_fraction: default_sat(),
            filter_init: FilterInit::Zero,
            variant: RuleVariant::Baseline,
            proportional_gain: None,
            curtailment_order: None,
        }
    }
}
