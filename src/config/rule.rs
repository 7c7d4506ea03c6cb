//! The rule-based supervisor's table (`[supervisor.rule_based]`): hycon's rules, the 0.6
//! `Baseline` or the 0.8 `Generic`.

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
