//! The rule-based supervisor's table (`[supervisor.rule_based]`): hycon's baseline rules.

use serde::{Deserialize, Serialize};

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
        }
    }
}
