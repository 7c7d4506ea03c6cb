//! The registry of supervisor kinds: a kind added as its own file and one registry entry (the
//! `hold` kind) is picked up by runs, sweeps, forecast studies and `decide` with no other change.

use super::common::{root, scenario, tmp_dir};
use hwb::Scenario;

/// `tiny` with a `hold` supervisor beside its rule.
fn with_hold(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(scenario("tiny")).unwrap().replace(
        "\"data/turbines/nrel_5MW.csv\"",
        &format!(
            "{:?}",
            root()
                .join("scenarios/data/turbines/nrel_5MW.csv")
                .display()
                .to_string()
        ),
    ) + "\n[[supervisor]]\nname = \"hold\"\n[supervisor.hold]\n";
    let p = dir.join("tiny_hold.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_kind_of_one_file_and_one_entry_runs_everywhere() {
    let dir = tmp_dir("registry_hold");
    let path = with_hold(&dir);
    let sc = Scenario::load(&path).unwrap();
    let results = hwb::workbench::run_many(&sc, &["hold".to_string()], None, true, false).unwrap();
    let rows = &results[0].trace.as_ref().unwrap().rows;
    let first = rows.iter().find(|r| r.decided).unwrap().decision.set_points;
    assert!(
        rows.iter()
            .filter(|r| r.decided)
            .all(|r| r.decision.set_points == first),
        "hold holds its first set points"
    );
    // A sweep over seeds runs it.
    let sweep = dir.join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nsupervisors = [\"hold\", \"rule\"]\n[axes]\nseed = [1, 2]\n",
            path.display().to_string()
        ),
    )
    .unwrap();
    let s = hwb::sweep::Sweep::load(&sweep).unwrap();
    assert_eq!(s.runs.iter().filter(|r| r.supervisor == "hold").count(), 2);
    let out = hwb::sweep::execute(
        &s,
        &hwb::sweep::SweepOptions {
            jobs: 1,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(out.len(), 4);
    // A forecast study lists it (it reads no forecast: once).
    let rows = hwb::workbench::forecast_study(&sc, &[0.1], 1).unwrap();
    assert!(
        rows.iter()
            .any(|r| r.supervisor == "hold" && r.forecast == "none"),
        "{rows:?}"
    );
    // `decide` builds it, and the state tag names its kind.
    let obs = hwb::workbench::parse_observation(
        &sc,
        &std::fs::read_to_string(root().join("tests/data/bad/hostile/messages/obs_ok.json"))
            .unwrap(),
    )
    .unwrap();
    let d = hwb::workbench::decide(&sc, "hold", &obs, None).unwrap();
    assert!(d.decision.set_points.is_finite());
}

#[test]
fn kinds_are_listed_from_the_registry() {
    let names = hwb::supervisor::registry::table_names();
    for k in hwb::supervisor::KINDS {
        assert!(names.contains(&format!("[supervisor.{}]", k.name)));
    }
    assert!(names.contains("[supervisor.hold]"));
}

#[test]
fn stepping_before_reset_is_an_error_not_a_panic() {
    for k in hwb::supervisor::KINDS {
        let text = format!("name = \"x\"\n[{}]\n{}", k.name, k.example);
        let entry: hwb::scenario::SupervisorEntry = toml::from_str(&text).unwrap();
        let mut sup = hwb::supervisor::registry::build(&entry).unwrap();
        let inputs = hwb::Inputs::empty(10, 1.0, 0.0);
        let f = hwb::PerfectForecast::new(&inputs);
        let obs = hwb::Observation::default();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| sup.step(&obs, &f)));
        let Ok(step) = r else {
            panic!("`{}` panicked when stepped before reset", k.name);
        };
        // Not a decision made from nothing: an error that says reset comes first.
        let e = step
            .err()
            .unwrap_or_else(|| panic!("`{}` decided before reset", k.name));
        assert!(e.to_string().contains("reset"), "`{}`: {e}", k.name);
    }
}
