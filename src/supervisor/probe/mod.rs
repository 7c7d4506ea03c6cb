//! `[supervisor.probe]`, a kind of the unit tests only: the proof that adding a kind is its
//! folder and one line of [`super::KINDS`]. It sends each generator to the load at
//! `gain` times its measured power (within its rating) and leaves the battery idle. The tests
//! below take it through every place that asks the registry — the declared ranges and `hwb
//! ranges`, scenario validation, the budget, runs and comparisons, `decide` with a saved state,
//! a sweep over its key, the search space — and nothing outside this folder names it.

use crate::config::ScenarioSpec;
use crate::error::Result;
use crate::forecast::Forecast;
use crate::limits::{Limit, c};
use crate::plant::ComponentSetPoints;
use crate::supervisor::registry::{self, Dim, Kind, KindCost, KindParams, Scale, dim};
use crate::supervisor::{Decision, Observation, RunContext, SetPoints, Supervisor};
use serde::{Deserialize, Serialize};

/// `[supervisor.probe]`.
pub static KIND: Kind = Kind {
    name: "probe",
    reads_forecasts: false,
    parse: registry::parse::<ProbeParams>,
    without_reference: None,
    example: "gain = 1.0\n",
    ranges: &[("", RANGES)],
    state_ranges: &[c("decisions", 0.0, 1e12, "-")],
    model_factors: &[],
};

/// The declared ranges of `[supervisor.probe]`.
const RANGES: &[Limit] = &[c("gain", 0.0, 2.0, "-")];

/// The table `[supervisor.probe]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeParams {
    /// Share of the measured generation sent to the load.
    pub gain: f64,
}

impl KindParams for ProbeParams {
    fn validate(&self, _spec: &ScenarioSpec) -> Result<()> {
        Ok(())
    }
    fn build(&self, name: &str) -> Box<dyn Supervisor> {
        Box::new(Probe {
            name: name.to_string(),
            gain: self.gain,
            ratings_kw: None,
            decisions: 0,
        })
    }
    fn cost(&self, _spec: &ScenarioSpec) -> KindCost {
        KindCost {
            decision_work: 3.0,
            ..KindCost::default()
        }
    }
    fn search_space(&self) -> &'static [Dim] {
        const SPACE: &[Dim] = &[dim("gain", 0.5, 1.5, Scale::Linear)];
        SPACE
    }
}

/// The supervisor.
struct Probe {
    name: String,
    gain: f64,
    /// The generators' ratings, kW, once `reset` has given it a plant.
    ratings_kw: Option<(f64, f64)>,
    decisions: u64,
}

impl Supervisor for Probe {
    fn name(&self) -> &str {
        &self.name
    }
    fn reset(&mut self, ctx: &RunContext, _forecast: &dyn Forecast) -> Result<()> {
        self.ratings_kw = Some((ctx.plant.wind_rating_kw(), ctx.plant.solar_rating_kw()));
        self.decisions = 0;
        Ok(())
    }
    fn step(&mut self, obs: &Observation, _forecast: &dyn Forecast) -> Result<Decision> {
        let Some((w, s)) = self.ratings_kw else {
            return Err(crate::error::Error::internal(format!(
                "supervisor `{}` stepped before reset",
                self.name
            )));
        };
        self.decisions += 1;
        Ok(Decision {
            set_points: SetPoints::from_components(&ComponentSetPoints {
                wind_kw: (self.gain * obs.wind_kw).clamp(0.0, w.max(0.0)),
                solar_kw: (self.gain * obs.solar_kw).clamp(0.0, s.max(0.0)),
                battery_kw: 0.0,
            }),
            ..Decision::default()
        })
    }
    fn lookahead_s(&self) -> Option<f64> {
        Some(0.0)
    }
    fn state_json(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "decisions": self.decisions }))
    }
    fn load_state_json(&mut self, state: &serde_json::Value) -> Result<()> {
        self.decisions = state["decisions"].as_u64().unwrap_or(0);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::error::ErrorKind;
    use crate::scenario::Scenario;
    use std::path::Path;

    /// A one-minute plant with the probe beside the rule.
    fn scenario(gain: &str) -> String {
        format!(
            r#"
[time]
start_utc = "2024-06-24T19:00:00Z"
duration_s = 60.0
dt_s = 1.0
supervisory_period_s = 1.0

[solar]
capacity_dc_kw = 5000.0
latitude_deg = 39.7442
longitude_deg = -105.1778
elevation_m = 1829.0

[inputs.solar.constant]
ghi_w_m2 = 800.0
dni_w_m2 = 700.0
dhi_w_m2 = 100.0
air_temp_c = 25.0

[demand.constant]
power_kw = 3000.0

[[supervisor]]
name = "rule"
[supervisor.rule_based]

[[supervisor]]
name = "p"
[supervisor.probe]
gain = {gain}
"#
        )
    }

    #[test]
    fn its_ranges_are_declared_checked_and_documented() {
        let md = crate::scenario::ranges_markdown();
        assert!(
            md.contains("| `supervisor[].probe.gain` | [0, 2] |"),
            "{md}"
        );
        assert!(
            md.contains("| `probe.decisions` | [0, 1000000000000] |"),
            "{md}"
        );
        let text = scenario("3.0");
        let e = Scenario::from_text(&text, Path::new("p.toml")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::OutOfRange);
        assert_eq!(e.field.as_deref(), Some("supervisor[1].probe.gain"));
        let line = text
            .lines()
            .position(|l| l.starts_with("gain = 3.0"))
            .unwrap()
            + 1;
        assert_eq!(e.line, Some(line));
        let e = Scenario::from_text(&scenario("1.0\ngian = 1.0"), Path::new("p.toml")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::UnknownKey, "{e}");
    }

    #[test]
    fn it_runs_compares_and_decides_like_a_shipped_kind() {
        let sc = Scenario::from_text(&scenario("0.5"), Path::new("p.toml")).unwrap();
        let results = crate::workbench::run_many(&sc, &[], None, false, false).unwrap();
        let probe = results.iter().find(|r| r.supervisor == "p").unwrap();
        let rule = results.iter().find(|r| r.supervisor == "rule").unwrap();
        assert_eq!(probe.metrics.n_decisions, 60);
        // Half the sun against the rule's tracking: the probe's shortfall is larger.
        assert!(probe.metrics.shortfall_mwh > rule.metrics.shortfall_mwh + 1e-3);
        // The budget counts its own declared work per decision.
        let entries: Vec<_> = sc.spec.supervisor.iter().collect();
        let est = crate::budget::estimate_run(&sc, &entries, crate::budget::Outputs::default());
        assert!(est.work() > 0.0);
        // `decide`, from a saved state, as `hwb decide --state` reads it.
        let obs = crate::workbench::parse_observation(
            &sc,
            r#"{"t_s": 10, "demand_kw": 3000, "wind_kw": 0, "solar_kw": 2000, "battery_kw": 0,
                "soc": 0.5, "wind_speed_mps": 0, "wind_dir_deg": 0, "ghi_w_m2": 800,
                "dni_w_m2": 700, "dhi_w_m2": 100, "air_temp_c": 25}"#,
        )
        .unwrap();
        let state = crate::workbench::parse_state(
            &sc,
            "p",
            r#"{"kind": "probe", "supervisor": "p", "state": {"decisions": 7}}"#,
        )
        .unwrap();
        let out = crate::workbench::decide(&sc, "p", &obs, Some(&state)).unwrap();
        assert_eq!(out.state.unwrap()["state"]["decisions"], 8);
        let bad = crate::workbench::parse_state(
            &sc,
            "p",
            r#"{"kind": "probe", "supervisor": "p", "state": {"decisions": -1}}"#,
        )
        .unwrap_err();
        assert_eq!(bad.field.as_deref(), Some("decisions"));
    }

    #[test]
    fn a_sweep_varies_its_key() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("p.toml"), scenario("0.5")).unwrap();
        let sweep = "base = \"p.toml\"\nsupervisors = [\"p\"]\n\n[[axes.param]]\n\
                     supervisor = \"p\"\nkey = \"probe.gain\"\nvalues = [0.5, 1.0]\n";
        std::fs::write(dir.path().join("s.toml"), sweep).unwrap();
        let sw = crate::sweep::Sweep::load(&dir.path().join("s.toml")).unwrap();
        let results = crate::sweep::execute(&sw, &crate::sweep::SweepOptions::default()).unwrap();
        assert_eq!(results.len(), 2);
        assert!(results[0].metrics.solar_mwh < results[1].metrics.solar_mwh);
        let bad = sweep.replace("[0.5, 1.0]", "[0.5, 2.5]");
        std::fs::write(dir.path().join("s.toml"), bad).unwrap();
        let e = crate::sweep::Sweep::load(&dir.path().join("s.toml")).unwrap_err();
        assert!(e.to_string().contains("probe.gain"), "{e}");
    }
}
