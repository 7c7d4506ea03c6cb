//! What the registry asks of the rule-based kind: its table, ranges, rules, build, cost and
//! search space.

use super::params::{BASELINE_ONLY_KEYS, RANGES, STATE_RANGES};
use super::{RuleBased, RuleComponent, RuleParams, RuleVariant};
use crate::config::{ScenarioSpec, SupervisorEntry};
use crate::error::{Error, Result};
use crate::supervisor::Supervisor;
use crate::supervisor::registry::{Dim, Kind, KindCost, KindParams, Scale, WithoutReference, dim};

/// `[supervisor.rule_based]`.
pub static KIND: Kind = Kind {
    name: "rule_based",
    reads_forecasts: false,
    parse,
    without_reference: Some(WithoutReference {
        when: "variant = \"generic\"",
        test: is_generic,
    }),
    example: "",
    ranges: &[("", RANGES)],
    state_ranges: STATE_RANGES,
    model_factors: &[],
};

/// What a tuner may change in the baseline rules: the full-battery threshold, the filter's
/// weight and the saturation test.
const BASELINE_SPACE: &[Dim] = &[
    dim("soc_threshold", 0.5, 0.99, Scale::Linear),
    dim("filter_alpha", 0.01, 1.0, Scale::Log),
    dim("saturation_fraction", 0.005, 0.2, Scale::Log),
];

/// What a tuner may change in the Generic rules: the wind farm tracking gain.
const GENERIC_SPACE: &[Dim] = &[dim("proportional_gain", 0.1, 10.0, Scale::Log)];

/// Whether the table asks for hycon's Generic rules, the only kind that runs without a
/// reference (no demand and no interconnect limit).
fn is_generic(table: &toml::Table) -> bool {
    table.get("variant").and_then(|v| v.as_str()) == Some("generic")
}

/// Reads the table. The Generic rules have no filter, threshold or saturation test: a key of
/// the baseline's would be silently ignored, so it is refused as written (its default cannot
/// be told from an absent key once read).
fn parse(e: &SupervisorEntry) -> Result<Box<dyn KindParams>> {
    if let Some(t) = e.kind_table()
        && is_generic(t)
        && let Some(key) = BASELINE_ONLY_KEYS.iter().find(|k| t.contains_key(**k))
    {
        return Err(Error::invalid(
            format!("rule_based.{key}"),
            "applies to the baseline rules only (`variant = \"generic\"` has no such setting)",
        ));
    }
    crate::supervisor::registry::parse::<RuleParams>(e)
}

impl KindParams for RuleParams {
    fn validate(&self, spec: &ScenarioSpec) -> Result<()> {
        crate::limits::check_serialized(&KIND.table_ranges(), self, "")?;
        let generic_only = |k: &str| {
            Error::invalid(
                format!("rule_based.{k}"),
                "applies to `variant = \"generic\"` only (the baseline rules have no such setting)",
            )
        };
        if self.variant == RuleVariant::Baseline {
            if self.curtailment_order.is_some() {
                return Err(generic_only("curtailment_order"));
            }
            if self.proportional_gain.is_some() {
                return Err(generic_only("proportional_gain"));
            }
        }
        if let Some(order) = &self.curtailment_order {
            let present = [
                (RuleComponent::Wind, spec.wind.is_some()),
                (RuleComponent::Solar, spec.solar.is_some()),
                (RuleComponent::Battery, spec.battery.is_some()),
            ];
            for (i, c) in order.iter().enumerate() {
                if order[..i].contains(c) {
                    return Err(Error::invalid(
                        format!("rule_based.curtailment_order[{i}]"),
                        format!("{c:?} is listed twice"),
                    ));
                }
            }
            if let Some((i, c)) = order
                .iter()
                .enumerate()
                .find(|(_, c)| present.iter().any(|(p, has)| p == *c && !has))
            {
                return Err(Error::invalid(
                    format!("rule_based.curtailment_order[{i}]"),
                    format!("the plant has no {c:?}"),
                ));
            }
            if let Some((c, _)) = present.iter().find(|(c, has)| *has && !order.contains(c)) {
                return Err(Error::invalid(
                    "rule_based.curtailment_order",
                    format!("the plant's {c:?} is missing (list every component it has)"),
                ));
            }
        }
        if spec.wind.is_none() && spec.solar.is_none() {
            return Err(Error::new(
                crate::error::ErrorKind::InvalidValue,
                "the rule-based supervisor needs wind or solar (hycon requires one)",
            ));
        }
        Ok(())
    }
    fn build(&self, name: &str) -> Box<dyn Supervisor> {
        Box::new(RuleBased::new(name, self.clone()))
    }
    fn cost(&self, _spec: &ScenarioSpec) -> KindCost {
        KindCost::default()
    }
    fn search_space(&self) -> &'static [Dim] {
        match self.variant {
            RuleVariant::Baseline => BASELINE_SPACE,
            RuleVariant::Generic => GENERIC_SPACE,
        }
    }
}
