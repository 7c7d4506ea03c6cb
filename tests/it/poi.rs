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

#[test]
fn a_scenario_without_demand_tracks_the_limit_or_runs_unlimited() {
    let path = root().join("scenarios/tiny.toml");
    let tiny = std::fs::read_to_string(&path).unwrap();
    // 15 min, so that a PJM score would exist (it needs 10 min).
    let tiny = tiny.replace("duration_s = 120.0", "duration_s = 900.0");
    let cut = tiny.find("[demand.step]").unwrap();
    let end = tiny.find("[[supervisor]]").unwrap();
    let no_demand = format!("{}{}", &tiny[..cut], &tiny[end..]);
    let with_demand = Scenario::from_text(&tiny, &path).unwrap();
    assert!(run_all(&with_demand, false)[0].metrics.pjm_score.is_some());
    // The baseline rules need a reference: refused, naming the supervisor.
    let e = Scenario::from_text(&no_demand, &path).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("supervisor[0].name"), "{e}");
    assert!(e.line.is_some(), "{e}");
    // hycon 0.8's Generic rules run without one, as hycon does: everything at its rating (the
    // battery discharging fully), and no tracking metric in the outputs — not NaN.
    let generic = no_demand.replace(
        "filter_init = \"first_measurement\"",
        "variant = \"generic\"",
    );
    let sc = Scenario::from_text(&generic, &path).unwrap();
    let r = &run_all(&sc, true)[0];
    let json = serde_json::to_value(&r.metrics).unwrap();
    for k in [
        "rmse_kw",
        "shortfall_mwh",
        "within_2pct_share",
        "mean_demand_kw",
    ] {
        assert!(json.get(k).is_none(), "{k} in {json}");
    }
    assert!(json.get("pjm_score").is_none_or(|v| v.is_null()), "{json}");
    assert!(r.metrics.pjm_base.is_none());
    assert!(r.metrics.plant_mwh > 0.0 && r.metrics.battery_discharge_mwh > 0.0);
    let csv = hwb::metrics::to_csv(&[("g".into(), r.metrics.clone())]);
    let (head, row) = csv.split_once('\n').unwrap();
    let col = head.split(',').position(|c| c == "rmse_kw").unwrap();
    assert_eq!(row.split(',').nth(col), Some(""), "{csv}");
    // Through the CLI: the trace's demand and error cells are empty (not `inf`), and the
    // report redraws from it (`hwb plot`).
    let dir = super::common::tmp_dir("no_demand");
    let file = dir.join("nodemand.toml");
    std::fs::write(
        &file,
        generic
            .replace("name = \"tiny\"", "name = \"nodemand\"")
            .replace(
                "\"data/",
                &format!("\"{}/", root().join("scenarios/data").display()),
            ),
    )
    .unwrap();
    let hwb = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_hwb"))
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let out = dir.join("out");
    hwb(&[
        "compare",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let trace = std::fs::read_to_string(out.join("nodemand/traces/rule.csv")).unwrap();
    let row = trace.lines().nth(1).unwrap();
    assert!(
        row.split(',').nth(1) == Some("") && row.split(',').nth(3) == Some(""),
        "{row}"
    );
    hwb(&["plot", out.join("nodemand").to_str().unwrap()]);
    // With a limit every supervisor has a reference, the limit: the baseline rules run too,
    // and the plant keeps to it.
    let limited = no_demand.replacen(
        "[wind]\n",
        "[plant]\ninterconnect_limit_kw = 3000.0\n\n[wind]\n",
        1,
    );
    let sc = Scenario::from_text(&limited, &path).unwrap();
    let r = &run_all(&sc, false)[0];
    assert!(r.metrics.rmse_kw.is_nan());
    // (An unaware plant would export its ~8 MW of spare generation above the 3 MW for the
    // whole 15 minutes, 2 MWh; the rule's start-up from uncurtailed leaves ~1 kWh.)
    assert!(
        r.metrics.poi_excess_mwh.unwrap() < 0.01,
        "{:?}",
        r.metrics.poi_excess_mwh
    );
}
