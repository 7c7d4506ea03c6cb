//! Every shipped scenario is re-run and held to its blessed metrics in `baselines/`.

use super::common::root;
use hwb::{Scenario, baseline, workbench};

#[test]
fn shipped_scenarios_match_their_baselines() {
    let mut failures = Vec::new();
    let mut checked = 0;
    let mut paths: Vec<_> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    for p in paths {
        let sc = Scenario::load(&p).unwrap();
        let bpath = root().join("baselines").join(format!("{}.json", sc.name));
        let old = match baseline::read(&bpath) {
            Ok(b) => b,
            Err(e) => {
                failures.push(format!(
                    "{}: no baseline ({e}); run `hwb bless {}`",
                    sc.name, sc.name
                ));
                continue;
            }
        };
        let results = workbench::run_many(&sc, &[], None, false, false).unwrap();
        let rows: Vec<_> = results
            .iter()
            .map(|r| (r.supervisor.clone(), r.metrics.clone()))
            .collect();
        let new = baseline::make(&sc, &rows).unwrap();
        if old.scenario_hash != new.scenario_hash {
            failures.push(format!(
                "{}: the scenario or its data changed since blessing (hash {} -> {}); re-bless if intended",
                sc.name, old.scenario_hash, new.scenario_hash
            ));
        }
        for m in baseline::compare(&old, &new) {
            failures.push(format!("{}: {m}", sc.name));
        }
        checked += 1;
    }
    assert!(
        failures.is_empty(),
        "baseline regressions:\n{}",
        failures.join("\n")
    );
    assert!(checked >= 4);
}
