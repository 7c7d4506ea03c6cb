//! The point-of-interconnection limit (`[plant] interconnect_limit_kw`): reported per step and
//! per run, respected by every supervisor kind, clipped by the plant when `enforce = true`.

use super::common::{root, scenario};
use hwb::Scenario;
use hwb::workbench::{self, RunResult, TraceSink};

/// `paper_charging` (demand ~48 MW) with a 40 MW limit, optionally enforced, and the Generic
/// rules beside its supervisors.
fn limited(enforce: Option<bool>) -> Scenario {
    let text = std::fs::read_to_string(scenario("paper_charging")).unwrap();
    let plant = match enforce {
        None => String::new(),
        Some(e) => format!("[plant]\ninterconnect_limit_kw = 40000.0\nenforce = {e}\n\n"),
    };
    let text = text.replacen("[wind]\n", &format!("{plant}[wind]\n"), 1)
        + "\n[[supervisor]]\nname = \"rule_generic\"\n[supervisor.rule_based]\nvariant = \"generic\"\n";
    Scenario::from_text(&text, &root().join("scenarios/paper_charging.toml")).unwrap()
}

fn run_all(sc: &Scenario, keep: bool) -> Vec<RunResult> {
    let inputs = hwb::build_inputs(sc).unwrap();
    sc.spec
        .supervisor
        .iter()
        .map(|e| {
            let sink = if keep {
                TraceSink::Memory
            } else {
                TraceSink::None
            };
            workbench::run_entry(sc, &inputs, e, &sink).unwrap()
        })
        .collect()
}

#[test]
fn every_supervisor_respects_the_limit_and_the_plant_reports_the_excess() {
    // Without a limit no POI metric is reported (absent, not NaN or 0).
    for r in run_all(&limited(None), false) {
        assert_eq!(r.metrics.poi_excess_mwh, None, "{}", r.supervisor);
        assert_eq!(r.metrics.poi_violation_s, None);
    }
    // With a 40 MW limit under a ~48 MW demand, an unaware supervisor would export ~8 MW above
    // it for the whole half hour (~4 MWh). FO's CBF row, the planners' LP row and the Generic
    // rules' reference keep the excess to start-up transients and one-step lags.
    let results = run_all(&limited(Some(false)), false);
    for r in &results {
        let excess = r.metrics.poi_excess_mwh.unwrap();
        let bound = match r.supervisor.as_str() {
            // hycon 0.6's Baseline rules know no limit; hwb caps their reference, but their
            // filter and curtail branches overshoot it (reported, not hidden).
            "rule" => 1.0,
            _ => 0.01,
        };
        assert!(
            excess < bound,
            "{}: {excess} MWh above the limit",
            r.supervisor
        );
        if r.supervisor.starts_with("dispatch") || r.supervisor.starts_with("fo") {
            assert!(
                r.metrics.poi_violation_s.unwrap() < 5.0,
                "{}: {:?} s",
                r.supervisor,
                r.metrics.poi_violation_s
            );
        }
    }
    let generic = results
        .iter()
        .find(|r| r.supervisor == "rule_generic")
        .unwrap();
    assert!(generic.metrics.poi_excess_mwh.unwrap() < 0.002);
    // Enforced: the plant clips its export at the limit (generation cut, counted as
    // curtailment), so nothing is left above it.
    let enforced = run_all(&limited(Some(true)), true);
    for r in &enforced {
        assert_eq!(r.metrics.poi_excess_mwh, Some(0.0), "{}", r.supervisor);
        let rows = &r.trace.as_ref().unwrap().rows;
        assert!(rows.iter().all(|x| x.plant.plant_kw <= 40_000.0 + 1e-6));
        assert!(rows.iter().all(|x| {
            (x.plant.plant_kw - (x.plant.wind_kw + x.plant.solar_kw + x.plant.battery_kw)).abs()
                < 1e-6
        }));
    }
    // The rule, which overshoots, loses that energy to curtailment instead.
    let curt = |rs: &[RunResult]| {
        rs.iter()
            .find(|r| r.supervisor == "rule")
            .unwrap()
            .metrics
            .curtailment_mwh
    };
    assert!(
        curt(&enforced) > curt(&results),
        "{} {}",
        curt(&enforced),
        curt(&results)
    );
}
