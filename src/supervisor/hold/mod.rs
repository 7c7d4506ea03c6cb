//! `[supervisor.hold]`: holds the set points of its first decision for the whole run — wind
//! and solar to the load at what they measured then, the battery idle. A do-nothing reference
//! for comparisons, and the smallest kind: one folder and one line of the registry.

use crate::config::ScenarioSpec;
use crate::error::Result;
use crate::forecast::Forecast;
use crate::plant::ComponentSetPoints;
use crate::supervisor::registry::{self, Kind, KindCost, KindParams};
use crate::supervisor::{Decision, Observation, RunContext, SetPoints, Status, Supervisor};
use serde::{Deserialize, Serialize};

/// `[supervisor.hold]`.
pub static KIND: Kind = Kind {
    name: "hold",
    reads_forecasts: false,
    parse: registry::parse::<HoldParams>,
    without_reference: None,
    example: "",
    ranges: &[],
    state_ranges: &[],
    model_factors: &[],
};

/// The table `[supervisor.hold]` (no keys).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HoldParams {}

impl KindParams for HoldParams {
    fn validate(&self, _spec: &ScenarioSpec) -> Result<()> {
        Ok(())
    }
    fn build(&self, name: &str) -> Box<dyn Supervisor> {
        Box::new(Hold {
            name: name.to_string(),
            held: None,
            ratings_kw: None,
        })
    }
    fn cost(&self, _spec: &ScenarioSpec) -> KindCost {
        KindCost::default()
    }
}

/// The supervisor: its first set points, held.
pub struct Hold {
    name: String,
    held: Option<SetPoints>,
    /// The generators' ratings, kW, once `reset` has given it a plant.
    ratings_kw: Option<(f64, f64)>,
}

impl Supervisor for Hold {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, ctx: &RunContext, _forecast: &dyn Forecast) -> Result<()> {
        self.held = None;
        self.ratings_kw = Some((ctx.plant.wind_rating_kw(), ctx.plant.solar_rating_kw()));
        Ok(())
    }
    fn step(&mut self, obs: &Observation, _forecast: &dyn Forecast) -> Result<Decision> {
        let Some((w, s)) = self.ratings_kw else {
            return Err(crate::error::Error::internal(format!(
                "supervisor `{}` stepped before reset",
                self.name
            )));
        };
        let set_points = *self.held.get_or_insert_with(|| {
            SetPoints::from_components(&ComponentSetPoints {
                wind_kw: obs.wind_kw.clamp(0.0, w.max(0.0)),
                solar_kw: obs.solar_kw.clamp(0.0, s.max(0.0)),
                battery_kw: 0.0,
            })
        });
        Ok(Decision {
            set_points,
            status: Status::Ok,
            ..Decision::default()
        })
    }
    fn lookahead_s(&self) -> Option<f64> {
        Some(0.0)
    }
}
